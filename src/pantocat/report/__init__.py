"""Figures and reports built only from stored results."""
