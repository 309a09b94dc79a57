"""Layering rules of DESIGN.md decision 10: ``srl_gym`` imports neither ``agents`` nor ``design_loop``, and no code
outside an env (``agents/``, ``srl_gym/multiagent/``) reads an env's private attributes."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def imported_top_levels(path: Path) -> set[str]:
    """Top-level package names imported anywhere in a module (module level and inside functions)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


def private_reads(path: Path) -> list[tuple[int, str]]:
    """``obj._name`` accesses where ``obj`` is not ``self``/``cls`` (a private attribute of another object)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            v = node.value
            if isinstance(v, ast.Name) and v.id in ("self", "cls"):
                continue
            if isinstance(v, ast.Call) and isinstance(v.func, ast.Name) and v.func.id == "super":
                continue
            out.append((node.lineno, ast.unparse(node)))
    return out


@pytest.mark.parametrize("path", _modules("srl_gym"), ids=lambda p: str(p.relative_to(ROOT)))
def test_srl_gym_imports_neither_agents_nor_design_loop(path):
    bad = imported_top_levels(path) & {"agents", "design_loop"}
    assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)}"


@pytest.mark.parametrize("path", _modules("agents") + _modules("srl_gym/multiagent"),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_env_attributes_outside_the_envs(path):
    bad = private_reads(path)
    assert not bad, f"{path.relative_to(ROOT)} reads private attributes: {bad}"


def test_the_checks_catch_what_they_look_for(tmp_path):
    """The detectors themselves: an import inside a function and a private read through a chain are found."""
    f = tmp_path / "m.py"
    f.write_text("def g(e):\n    from agents.scripted import X\n    return e.physics._jac, self._ok\n")
    assert imported_top_levels(f) == {"agents"}
    assert private_reads(f) == [(3, "e.physics._jac")]
