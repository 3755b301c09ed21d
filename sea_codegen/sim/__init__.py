"""Simulation: the implemented closed loop, linear (frequency domain) and in time."""
