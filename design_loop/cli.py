"""One error style for the design-loop command lines (``run``, ``compare``, ``report``).

Every error is one line on stderr, ``error: <what, the value, the allowed range or the fix>``; the exit code is 2
for a usage error (bad option or config value, a path that is not a study) and 1 for a failure (a locked, damaged
or read-only store, a study whose every evaluation failed, an unexpected exception); Ctrl-C stops with one line
and exit code 130. ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from srl_gym.errors import ConfigError, exit_code, one_line, run_cli  # noqa: F401 (re-exported)


class ArgumentParser(argparse.ArgumentParser):
    """``argparse`` with one-line usage errors (exit code 2) and a ``--debug`` flag."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.add_argument("--debug", action="store_true", help="show the traceback of an error")

    def error(self, message: str):
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def check_int(name: str, value: int | None, low: int, high: int | None = None) -> None:
    """A command-line integer in [low, high] (None: not given), else a ConfigError naming it and the range."""
    if value is None:
        return
    if value < low or (high is not None and value > high):
        rng = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ConfigError(f"{name} = {value} must be {rng}")


def run_main(body: Callable[[], int], debug: bool, interrupted: str | Callable[[], str] = "interrupted") -> int:
    """Run a command's ``body`` with the error style above (`srl_gym.errors.run_cli`)."""
    return run_cli(body, debug, interrupted)
