"""Seed 004: fully distributed task-space formation tracking of heterogeneous arms."""
