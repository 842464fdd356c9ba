"""Finite-element discretization: mesh, element matrices, banded assembly."""
