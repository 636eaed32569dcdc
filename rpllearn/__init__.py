"""rpllearn: declarative, executable robot learning problems."""

__version__ = "0.1.0"
__all__ = ["__version__"]
