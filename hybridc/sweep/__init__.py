"""Gait libraries: `hybridc sweep` (run.py) solves one compiled problem over a line or a grid of runtime values."""
