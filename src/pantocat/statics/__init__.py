"""Statics: form finding of the initial configuration, static equilibrium, elasticity."""
