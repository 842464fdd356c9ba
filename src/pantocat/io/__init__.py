"""Reading and writing case files and results."""
