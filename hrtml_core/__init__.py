"""hrtml: human-robot teaming with language feedback in an Overcooked-style kitchen."""

__version__ = "0.1.0"
