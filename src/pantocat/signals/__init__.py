"""Signal processing: filters and contact-force statistics."""
