"""Time integration of the pantograph-catenary interaction."""
