"""Numeric design: the Kalman filter, the controller gains and what each step bakes in."""
