"""YAML configuration files parsed into frozen dataclasses, with errors that say what is wrong.

Rules (DESIGN.md decision 9):
- an unknown key raises :class:`ConfigError` with a "did you mean" suggestion;
- a string where a number is expected is rejected (PyYAML reads ``1e5`` as the string ``"1e5"``);
- booleans are not accepted as numbers, and numbers must be finite;
- the error names the file and the dotted path of the offending key.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, Union, get_args, get_origin, get_type_hints

import yaml

from srl_gym.errors import ConfigError

T = TypeVar("T")

_PACKAGE_ROOT = Path(__file__).resolve().parent


def config_dir() -> Path:
    """Folder holding the shipped YAML configs.

    ``$SRL_GYM_CONFIG_DIR`` wins; then the repository's top-level ``configs/`` (source checkout or
    editable install); then the copy packaged in the wheel as ``srl_gym/configs``.
    """
    env = os.environ.get("SRL_GYM_CONFIG_DIR")
    if env:
        return Path(env)
    repo = _PACKAGE_ROOT.parent / "configs"
    if repo.is_dir():
        return repo
    return _PACKAGE_ROOT / "configs"


def resolve_config_path(name_or_path: str | os.PathLike, kind: str, listed=None) -> Path:
    """Path of a config given a file path or a bare name looked up in ``configs/<kind>/``; ``listed(path) -> bool``
    picks the files the error message offers (e.g. only the human configs among ``configs/human``'s tables)."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    if len(p.parts) > 1:
        raise ConfigError(f"cannot read config file {p}: no such file")
    candidate = config_dir() / kind / (p.name if p.suffix in (".yaml", ".yml") else p.name + ".yaml")
    if candidate.exists():
        return candidate
    available = sorted(f.stem for f in (config_dir() / kind).glob("*.yaml") if listed is None or listed(f))
    hint = difflib.get_close_matches(str(name_or_path), available, n=1)
    msg = f"no {kind} config named {str(name_or_path)!r}; available: {', '.join(available) or 'none'}"
    if hint:
        msg += f" (did you mean {hint[0]!r}?)"
    raise ConfigError(msg)


def load_yaml(path: str | os.PathLike) -> dict[str, Any]:
    """Read a YAML mapping; missing files and syntax errors become :class:`ConfigError`."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"cannot read config file {path}: {exc.strerror or exc}") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: invalid YAML: {exc}") from exc
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def load_config(cls: type[T], path: str | os.PathLike, overrides: dict[str, Any] | None = None) -> T:
    """Load ``path`` into the frozen dataclass ``cls`` (``overrides`` replace top-level keys)."""
    data = load_yaml(path)
    if overrides:
        data = {**data, **overrides}
    return from_mapping(cls, data, where=str(path))


def from_mapping(cls: type[T], data: Any, where: str = "<config>") -> T:
    """Build dataclass ``cls`` from a (YAML) mapping, validating every key and value type."""
    return _convert(cls, data, where, "")


# ----------------------------------------------------------------------------------------------
def _fail(where: str, key: str, msg: str) -> typing.NoReturn:
    loc = f"{where}: {key}" if key else where
    raise ConfigError(f"{loc}: {msg}")


def _convert(tp: Any, value: Any, where: str, key: str) -> Any:
    origin = get_origin(tp)
    if tp is Any:
        return value
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        return _convert_dataclass(tp, value, where, key)
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(arg, value, where, key)
            except ConfigError as exc:
                errors.append(str(exc))
        _fail(where, key, f"value {value!r} matches none of the allowed types ({'; '.join(errors)})")
    if origin is Literal:
        allowed = get_args(tp)
        if value not in allowed:
            hint = difflib.get_close_matches(str(value), [str(a) for a in allowed], n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            _fail(where, key, f"{value!r} is not one of {list(allowed)}{extra}")
        return value
    if tp is float:
        return _as_float(value, where, key)
    if tp is int:
        if isinstance(value, float) and value.is_integer():  # 2.0e5 (YAML needs the dot for an exponent)
            return int(value)
        if isinstance(value, str):
            try:
                float(value)
            except ValueError:
                pass
            else:
                _fail(where, key, f"expected an integer, got the string {value!r}; YAML reads exponents without a "
                                  f"dot (e.g. 1e5) as strings: write 100000 or 1.0e5")
        if isinstance(value, bool) or not isinstance(value, int):
            _fail(where, key, f"expected an integer, got {type(value).__name__} {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            _fail(where, key, f"expected true/false, got {type(value).__name__} {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            _fail(where, key, f"expected a string, got {type(value).__name__} {value!r}")
        return value
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, (list, tuple)):
            _fail(where, key, f"expected a list, got {type(value).__name__} {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, where, f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            _fail(where, key, f"expected a list of {len(args)} values, got {len(value)}: {value!r}")
        return tuple(_convert(a, v, where, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if origin in (dict, types.MappingProxyType):
        ktype, vtype = get_args(tp)
        if not isinstance(value, dict):
            _fail(where, key, f"expected a mapping, got {type(value).__name__} {value!r}")
        out = {}
        for k, v in value.items():
            sub = f"{key}.{k}" if key else str(k)
            out[_convert(ktype, k, where, sub)] = _convert(vtype, v, where, sub)
        return types.MappingProxyType(out)
    raise TypeError(f"config loader does not support type {tp!r} (at {where}: {key})")


def _as_float(value: Any, where: str, key: str) -> float:
    if isinstance(value, bool):
        _fail(where, key, f"expected a number, got boolean {value!r}")
    if isinstance(value, str):
        _fail(
            where,
            key,
            f"expected a number, got the string {value!r}; YAML reads exponents without a dot "
            f"(e.g. 1e5) as strings: write 1.0e5",
        )
    if not isinstance(value, (int, float)):
        _fail(where, key, f"expected a number, got {type(value).__name__} {value!r}")
    f = float(value)
    if not math.isfinite(f):
        _fail(where, key, f"expected a finite number, got {value!r}")
    return f


def _convert_dataclass(cls: type, value: Any, where: str, key: str) -> Any:
    if isinstance(value, cls):
        return value
    if not isinstance(value, dict):
        _fail(where, key, f"expected a mapping for {cls.__name__}, got {type(value).__name__} {value!r}")
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in value if k not in fields]
    if unknown:
        k = unknown[0]
        hint = difflib.get_close_matches(str(k), list(fields), n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        sub = f"{key}.{k}" if key else str(k)
        _fail(where, sub, f"unknown key {k!r} for {cls.__name__}{extra} (allowed: {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        sub = f"{key}.{name}" if key else name
        if name in value:
            kwargs[name] = _convert(hints[name], value[name], where, sub)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            _fail(where, sub, f"missing required key {name!r} for {cls.__name__}")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (ValueError, TypeError) as exc:
        _fail(where, key, str(exc))
