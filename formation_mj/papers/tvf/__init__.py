"""Seed 001: time-varying formation tracking with collision avoidance (front-point control)."""
