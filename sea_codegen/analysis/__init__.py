"""Analysis on top of the simulation: tuning, model errors, the Sec. 6/7 experiments, figures."""
