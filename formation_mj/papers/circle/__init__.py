"""Seed 000: distributed event- and self-triggered circular formation of anonymous robots."""
