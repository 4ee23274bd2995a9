"""Subcommands of the ``roadmu`` command line, one module each (roadmu/cli.py lists them); each
defines ``register(subparsers)``, which adds its subparser and sets the function that runs it."""

__all__ = [
    "arguments",
    "bench",
    "dataset",
    "evaluate",
    "regress",
    "replay",
    "scenarios",
    "simulate",
    "ssp",
    "sweep",
    "train",
]
