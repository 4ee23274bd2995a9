"""Subcommands of the ``roadmu`` command line, one module each (see roadmu/cli.py)."""
