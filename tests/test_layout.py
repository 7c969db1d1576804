"""The house: no import circle inside ``envs``, no import that runs back up the stages of ``humam_legged``, and no
module that sizes anything for a robot at import."""

from __future__ import annotations

import ast
import importlib
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGES = ("models", "rl", "policy", "evaluation", "study")
"""``humam_legged``'s stages, in order: a module may import its own stage and the ones before it."""


def _module(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")


def _runtime_imports(path: Path) -> set[str]:
    """Project modules ``path`` imports when it runs (inside functions too), ``if TYPE_CHECKING:`` blocks left out;
    ``from pkg import mod`` counts as ``pkg.mod`` where that is a module."""
    tree = ast.parse(path.read_text())
    skipped = {
        id(n)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and ast.unparse(node.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING")
        for n in ast.walk(node)
    }
    found = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                is_module = (ROOT / Path(*sub.split("."))).with_suffix(".py").is_file()
                is_package = (ROOT / Path(*sub.split("."))).is_dir()
                found.add(sub if is_module or is_package else node.module)
    return {m for m in found if m.split(".")[0] in ("envs", "humam_legged")}


def _graph(package: str) -> dict[str, set[str]]:
    return {_module(p): _runtime_imports(p) for p in (ROOT / package).rglob("*.py")}


def test_envs_has_no_import_circle():
    graph = {m: {d for d in deps if d.startswith("envs")} for m, deps in _graph("envs").items()}
    state: dict[str, str] = {}

    def visit(module: str, path: list[str]) -> None:
        state[module] = "open"
        for dep in sorted(graph.get(module, ())):
            if state.get(dep) == "open":
                raise AssertionError("import circle: " + " -> ".join([*path[path.index(dep) :], dep]))
            if dep not in state:
                visit(dep, [*path, dep])
        state[module] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])


def test_no_stage_imports_a_later_one():
    upward = []
    for module, deps in _graph("humam_legged").items():
        parts = module.split(".")
        if len(parts) < 2 or parts[1] not in STAGES:
            continue
        for dep in deps:
            dep_parts = dep.split(".")
            if len(dep_parts) > 1 and dep_parts[1] in STAGES and STAGES.index(dep_parts[1]) > STAGES.index(parts[1]):
                upward.append(f"{module} -> {dep}")
    assert not upward, upward


def test_importing_every_module_loads_no_robot(monkeypatch):
    """Every module of ``envs`` and ``humam_legged`` imports without reading a robot spec: sizes come from the spec
    a caller passes, never from one read at import."""
    from envs.robot import spec

    loaded = []
    monkeypatch.setattr(spec, "_load", lambda path: loaded.append(path) or (_ for _ in ()).throw(AssertionError))
    names = sorted(_module(p) for package in ("envs", "humam_legged") for p in (ROOT / package).rglob("*.py"))
    saved = {
        name: sys.modules.pop(name) for name in list(sys.modules) if name.split(".")[0] in ("envs", "humam_legged")
    }
    saved.pop("envs.robot.spec", None)
    sys.modules["envs.robot.spec"] = spec  # the patched loader
    try:
        for name in names:
            if name != "envs.robot.spec":
                importlib.import_module(name)
    finally:
        for name in [n for n in sys.modules if n.split(".")[0] in ("envs", "humam_legged")]:
            del sys.modules[name]
        sys.modules.update(saved)
        sys.modules["envs.robot.spec"] = spec
    assert not loaded, f"read at import: {loaded}"
