"""The argument parser of deeprl's argparse commands (``deeprl.evaluate``, ``deeprl.compare``):
argparse's, whose errors are one line and exit status 2 (argparse prints its usage block first)."""

from __future__ import annotations

import argparse
import sys


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are ``<label>: error: <argument>: <what was wrong>``, one line.
    ``--help`` still prints the usage and every argument."""

    def __init__(self, *args, label: str = "deeprl", **kwargs):
        super().__init__(*args, **kwargs)
        self.label = label

    def error(self, message: str) -> None:  # argparse's hook: it prints the usage, then this message
        required = "the following arguments are required: "
        if message.startswith(required):
            names = message[len(required):]
            message = f"{names}: expected a value, got nothing ({self.prog} --help)"
        print(f"{self.label}: error: {message.removeprefix('argument ')}", file=sys.stderr, flush=True)
        sys.exit(2)


class Once(argparse.Action):
    """An option given at most once: a second ``--format`` is an error, not "the last one wins"."""

    def __call__(self, parser, namespace, values, option_string=None):
        if getattr(namespace, f"_{self.dest}_given", False):
            parser.error(f"argument {option_string}: expected once, got a second value ({values!r} after "
                         f"{getattr(namespace, self.dest)!r})")
        setattr(namespace, f"_{self.dest}_given", True)
        setattr(namespace, self.dest, values)


def add_run_directory_flags(parser: argparse.ArgumentParser) -> None:
    """The two flags of a command that loads someone's run directory (``deeprl.evaluate``, ``deeprl.export``)."""
    from deeprl.config.files import TRUST_FLAG, UNVERIFIED_FLAG

    parser.add_argument(TRUST_FLAG, action="store_true",
                        help="build the networks the run's config names even when deeprl does not ship them "
                             "(their code runs: only for a run directory you trust)")
    parser.add_argument(UNVERIFIED_FLAG, action="store_true",
                        help="load a checkpoint without file digests (written before deeprl recorded them)")


def integer(low: int, high: int | None = None):
    """An argparse ``type``: an integer in [low, high], its error naming both ends and the value."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < low or (high is not None and value > high):
            bound = f"in [{low}, {high}]" if high is not None else f">= {low}"
            raise argparse.ArgumentTypeError(f"expected an integer {bound}, got {text!r}")
        return value

    parse.__name__ = "integer"
    return parse


__all__ = ["Once", "OneLineParser", "integer"]
