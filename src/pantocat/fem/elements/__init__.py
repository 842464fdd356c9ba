"""Element matrices, one element type per module."""
