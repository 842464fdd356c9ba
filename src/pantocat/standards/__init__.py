"""Standards: EN 50318 acceptance ranges and the validation of the reference model."""
