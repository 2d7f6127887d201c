"""Figures, animation and the HTML report of a solved and simulated gait."""
