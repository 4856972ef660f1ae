"""The package's version (one place: the package's ``__init__`` and the commands read it)."""

__version__ = "0.1.0"
