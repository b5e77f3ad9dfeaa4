"""The ``msk`` argument parser, assembled from one module per command group.

A command group is a module ``msk_cli.<name>_cmd`` with a function
``register(commands, parents)`` that adds its subcommand(s) to ``commands`` (the
``add_subparsers()`` of ``msk``), taking shared option groups from ``parents``
(:class:`msk_cli.parents.Parents`), and sets ``func`` to a function of the parsed
arguments that returns the exit status. Adding a group is one module and one name in
:data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, NoReturn, cast

from msk_cli.parents import Parents, build_parents

COMMANDS = ("model", "simulate", "solve", "worker", "serve", "coordinator", "jobs", "study",
            "bench")
"""The command groups in the order ``msk --help`` lists them; ``"x"`` is ``msk_cli.x_cmd``."""

if TYPE_CHECKING:
    Commands = argparse._SubParsersAction[argparse.ArgumentParser]
else:  # what ``add_subparsers()`` returns (not subscriptable at run time)
    Commands = argparse._SubParsersAction
Register = Callable[[Commands, Parents], None]

DESCRIPTION = "msk: model information, equilibrium, simulation, solves, services and benchmarks."


class MskArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr, exit status 2."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {text} (see '{self.prog} --help')\n")


def register_function(name: str) -> Register:
    """The ``register`` function of the command group ``name``."""
    register: Register = importlib.import_module(f"msk_cli.{name}_cmd").register
    return register


def build_parser() -> argparse.ArgumentParser:
    """The whole ``msk`` parser; each parsed namespace carries the command's ``func``."""
    parser = MskArgumentParser(prog="msk", description=DESCRIPTION)
    commands = cast("Commands", parser.add_subparsers(dest="command", required=True))
    parents = build_parents()
    for name in COMMANDS:
        register_function(name)(commands, parents)
    return parser
