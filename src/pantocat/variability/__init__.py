"""Variability of the line and the train: random signals and irregular geometry (seeds 000, 002)."""
