"""Command-line interface: a thin layer over the library API.

Each subcommand lives in its own module exposing ``register(subparsers)``, which adds its parser and
sets ``func`` (taking the parsed arguments, returning an exit code). Bad input of any kind ends in one
line on stderr and exit code 2, with no output written; the library itself prints nothing.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import InputError
from . import atlas as _atlas
from . import compare as _compare
from . import compare_models as _compare_models
from . import pulse as _pulse
from . import fit as _fit
from . import reproduce as _reproduce
from . import simulate as _simulate

COMMANDS = [_simulate, _compare, _atlas, _pulse, _fit, _compare_models, _reproduce]
"""Subcommand modules, in help order."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own usage errors: one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = _Parser(prog="fraccrash", description="Fractional viscoelastic crash models: simulate, fit, sweep.")
    parser.add_argument("--version", action="version", version=f"fraccrash {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"fraccrash: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fraccrash: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
