"""``roadmu scenarios``: list the scenario catalogue (name, kind, paper reference, description)."""

from __future__ import annotations

import argparse

from roadmu.commands.simulate import list_scenarios


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("scenarios", help="list the scenario catalogue", description=__doc__)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:  # noqa: ARG001 (the subcommand takes no options)
    print(list_scenarios())
    return 0
