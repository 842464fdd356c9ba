"""``python -m pantocat``: the command-line interface (:mod:`pantocat.cli`)."""

from pantocat.cli import entry_point

if __name__ == "__main__":
    entry_point()
