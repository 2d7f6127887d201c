"""Closed-loop simulation of a solved gait: the controller of eq. (19) on the constrained dynamics (eqs. 9–11),
guards and reset maps (eqs. 12–15), and the Poincaré return map of the periodic orbit."""
