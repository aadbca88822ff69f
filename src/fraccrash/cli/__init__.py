"""Command-line interface: a thin layer over the library API.

Each subcommand lives in its own module exposing ``register(subparsers)``, which adds its parser and
sets ``func`` (taking the parsed arguments, returning an exit code), and ``OUTPUTS``, the set of files it
owns in ``--out``. Command modules import only the standard library at module level; the numerical
machinery (numpy, scipy, matplotlib, numba) is imported when a command runs, so ``--help`` and
``--version`` answer at once. Bad input of any kind ends in one line on stderr and exit code 2, with no
output written; the library itself prints nothing.
"""

from __future__ import annotations

import argparse
from concurrent.futures import BrokenExecutor
import re
import sys
import warnings

from . import atlas as _atlas
from . import compare as _compare
from . import compare_models as _compare_models
from . import fit as _fit
from . import pulse as _pulse
from . import reproduce as _reproduce
from . import simulate as _simulate

COMMANDS = [_simulate, _compare, _atlas, _pulse, _fit, _compare_models, _reproduce]
"""Subcommand modules, in help order."""


FLAGS = {"vary": "--vary", "log": "--log", "free": "--free", "bounds": "--bound", "starts": "--starts",
         "workers": "--workers", "scheduler": "--scheduler", "batch_size": "--batch-size", "out": "--out",
         "cfc": "--cfc", "window": "--window", "channel": "--channel", "unit": "--unit", "time_unit": "--time-unit",
         "time_column": "--time-column", "value_column": "--value-column", "v0": "--v0", "mass": "--mass",
         "on": "--on", "t0": "--t0", "scheme": "--scheme", "dt": "--dt", "t_end": "--t-end",
         "rtol": "--rtol", "atol": "--atol"}
"""The library's argument names and the flags that set them: library errors name the argument (a field
``free``, or the name in backquotes in a rule's text); the command line names the flag instead."""

_ARGUMENT = re.compile(r"`(\w+)`")


def flag_message(exc) -> str:
    """A library :class:`~fraccrash.errors.InputError` as the command line says it: one line, with the
    library's argument names replaced by the flags that set them."""
    head, sep, rest = exc.field.partition(" ")
    field = FLAGS.get(head, head) + sep + rest
    rule = _ARGUMENT.sub(lambda m: FLAGS.get(m.group(1), m.group(1)), exc.rule)
    text = f"{field}: {rule}" if field else rule
    if exc.source:
        text = f"{exc.source}: {text}"
    return " ".join(text.split())


class _StoreOnce(argparse._StoreAction):
    """An option that takes one value refuses a second one (argparse keeps the last silently: ``--dt 1e-4
    --dt 1e-3`` ran at 1e-3)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.given = False

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        if option_string is not None:
            if self.given:
                parser.error(f"{'/'.join(self.option_strings)}: given twice (give it once)")
            self.given = True
        super().__call__(parser, namespace, values, option_string)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.register("action", None, _StoreOnce)
        self.register("action", "store", _StoreOnce)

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
    from ..errors import InputError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            # numpy's floating-point warnings (an overflowing scheme) would spill onto the terminal before the
            # one-line error: every result is checked for non-finite values and refused by name instead
            warnings.filterwarnings("ignore", r"(overflow|invalid value|divide by zero) encountered", RuntimeWarning)
            return int(args.func(args) or 0)
    except InputError as exc:
        print(f"fraccrash: error: {flag_message(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fraccrash: interrupted", file=sys.stderr)
        return 130
    except BrokenExecutor as exc:
        # a worker process died (killed, or by the out-of-memory killer): not bad input, and what was finished
        # is on disk (an atlas resumes from it), so one line instead of the pool's traceback
        print(f"fraccrash: error: a worker process died ({exc.__class__.__name__}: killed, or out of memory); "
              "work finished before it is kept: run the same command again to resume an atlas", file=sys.stderr)
        return 1
    finally:
        from ._output import end_compilation_notice

        end_compilation_notice()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
