"""Code generation: SymPy expressions → CasADi functions → C (see :mod:`.sx`)."""
