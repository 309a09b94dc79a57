"""The keyword arguments every registered id accepts, read from the env classes' signatures (issue 20 item 1).

``python -m srl_gym.env_options`` prints the Markdown table the README carries between its ``env-options`` markers;
``--check README.md`` exits 1 if the README's copy differs from the code (a test runs it).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import sys
from pathlib import Path

from srl_gym.errors import run_cli
from srl_gym.registration import ENVS

BEGIN, END = "<!-- env-options:begin (python -m srl_gym.env_options) -->", "<!-- env-options:end -->"


def _load(entry: str):
    module, name = entry.split(":")
    return getattr(importlib.import_module(module), name)


def _params(cls) -> dict[str, object]:
    """Named keyword arguments of ``cls`` and their defaults (`srl_gym.envs.base.init_kwargs`)."""
    from srl_gym.envs.base import init_kwargs

    return init_kwargs(cls)


def env_kwargs(env_id: str) -> dict[str, object]:
    """Every keyword argument ``gym.make(env_id, ...)`` accepts, with its default. A HumanSRL view passes what it
    does not take itself to the parallel env and on to its task's single-agent env, so those count too."""
    cls = _load(ENVS[env_id][0])
    out = _params(cls)
    if isinstance(getattr(cls, "task", None), str) and "**" in str(inspect.signature(cls.__init__)):
        from srl_gym.multiagent.human_srl_v0 import HumanSRLParallelEnv
        from srl_gym.multiagent.tasks import CORE_ENVS

        for extra in (_params(HumanSRLParallelEnv), _params(_load(CORE_ENVS[cls.task]))):
            for k, v in extra.items():
                out.setdefault(k, v)
        out.pop("task", None)  # fixed by the id
    return out


def _short(v) -> str:
    if v is inspect.Parameter.empty:
        return "required"
    text = repr(v)
    return text if len(text) <= 14 else text[:11] + "..."


def table() -> str:
    """Markdown: one row per keyword argument that two or more ids accept (the cell: its default there, "-" where
    the id does not take it), then each id's other arguments."""
    ids = list(ENVS)
    kw = {i: env_kwargs(i) for i in ids}
    count: dict[str, int] = {}
    for i in ids:
        for k in kw[i]:
            count[k] = count.get(k, 0) + 1
    shared = [k for k in sorted(count, key=lambda k: (-count[k], k)) if count[k] >= 2]
    names = [i.split("/")[1] for i in ids]
    lines = ["| argument | " + " | ".join(names) + " |", "|---|" + "---|" * len(ids)]
    for k in shared:
        cells = [f"`{_short(kw[i][k])}`" if k in kw[i] else "-" for i in ids]
        lines.append(f"| `{k}` | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Arguments only one id takes:")
    lines.append("")
    for i, n in zip(ids, names):
        own = [k for k in kw[i] if count[k] == 1]
        lines.append(f"- {n}: " + (", ".join(f"`{k}`" for k in own) if own else "none"))
    return "\n".join(lines)


def readme_block(text: str) -> str | None:
    """The table between the markers of ``text`` (None without markers)."""
    if BEGIN not in text or END not in text:
        return None
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m srl_gym.env_options", description=__doc__.splitlines()[0])
    ap.add_argument("--check", metavar="README", help="exit 1 if README's table differs from the code's")
    ap.add_argument("--write", metavar="README", help="replace README's table with the code's")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    args = ap.parse_args(argv)
    return run_cli(lambda: _run(args), args.debug)


def _run(args) -> int:
    t = table()
    path = args.check or args.write
    if path is None:
        print(t)
        return 0
    text = Path(path).read_text()
    block = readme_block(text)
    if block is None:
        print(f"{path}: no env-options markers ({BEGIN} ... {END})", file=sys.stderr)
        return 1
    if args.write:
        head, rest = text.split(BEGIN, 1)
        Path(path).write_text(head + BEGIN + "\n" + t + "\n" + END + rest.split(END, 1)[1])
        print(f"wrote the env-options table into {path}")
        return 0
    if block != t:
        print(f"{path}: the env-options table differs from the env signatures; run "
              f"python -m srl_gym.env_options --write {path}", file=sys.stderr)
        return 1
    print(f"{path}: the env-options table matches the env signatures")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
