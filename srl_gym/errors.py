"""Exception tree of srl-gym: every error the package raises on bad input derives from SRLGymError."""

from __future__ import annotations

import sys
from collections.abc import Callable


class SRLGymError(Exception):
    """Base class of all srl-gym errors."""


class InvalidDesignError(SRLGymError, ValueError):
    """A design vector or structure that cannot be built (names the field, value and allowed range)."""


class ConfigError(SRLGymError, ValueError):
    """A malformed configuration: unknown key, wrong type, missing file, unparsable YAML."""


class PhysicsDivergenceError(SRLGymError, RuntimeError):
    """The MuJoCo simulation produced non-finite state or tripped a divergence warning."""


# ------------------------------------------------------------------------------ the command lines' error style
def one_line(text, limit: int = 2000) -> str:
    """``text`` on one line (YAML and SQLite messages span several)."""
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


def exit_code(exc: BaseException) -> int:
    """2 for a usage error (a bad option or config value; an error marked ``usage``), 1 for a failure."""
    return 2 if isinstance(exc, ConfigError) or getattr(exc, "usage", False) else 1


def run_cli(body: Callable[[], int], debug: bool, interrupted: str | Callable[[], str] = "interrupted") -> int:
    """Run a command's ``body`` with one error style (every srl-gym CLI): an error is one line on stderr,
    ``error: ...``, exit code 2 for usage errors and 1 for failures (an unexpected exception says how to see its
    traceback); Ctrl-C is one line and exit code 130; ``debug`` re-raises instead (the traceback)."""
    try:
        return body()
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{interrupted() if callable(interrupted) else interrupted} (Ctrl-C)", file=sys.stderr)
        return 130
    except SRLGymError as exc:
        if debug:
            raise
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return exit_code(exc)
    except Exception as exc:  # noqa: BLE001 - one line unless --debug
        if debug:
            raise
        print(f"error: {type(exc).__name__}: {one_line(exc)} (rerun with --debug for the traceback)",
              file=sys.stderr)
        return 1
