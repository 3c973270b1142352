"""The package layout: `controller/` in rooms whose imports run one way, small files.

Every import of a controller module (at module level or inside a function, type-checking blocks
included) must go to a room of the same layer or below. Within a layer, the rooms named as peers
import neither each other (the MPC and the missions share only the modes below them).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTROLLER = ROOT / "controller"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("controller.disturbances", "controller.settings"),
    ("controller.modes",),
    ("controller.mpc", "controller.missions"),
    ("controller.baselines",),
    ("controller.kinds", "controller.closed_loop"),
    ("controller.reports", "controller.analysis", "controller.campaign"),
)
"""The rooms (subpackages) and top-level modules of `controller/`, bottom to top."""

PEERS = ({"controller.mpc", "controller.missions"},)
"""Rooms of one layer that must not import each other."""

MAX_TOP_LEVEL_MODULES = 6
MAX_LINES = 450


def _room(module: str) -> str:
    parts = module.split(".")
    return ".".join(parts[:2])


def _layer(room: str) -> int:
    for i, rooms in enumerate(LAYERS):
        if room in rooms:
            return i
    raise AssertionError(f"{room} is in no layer of tests/test_layout.py: give it one")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    out: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append(node.module)
            # `from controller import kinds` imports the module controller.kinds
            if node.module == "controller":
                out.extend(f"controller.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.extend(a.name for a in node.names)
    return [m for m in out if m.startswith("controller.")]


def _controller_files() -> list[Path]:
    return sorted(p for p in CONTROLLER.rglob("*.py") if "__pycache__" not in p.parts)


def test_controller_rooms_import_downward_only() -> None:
    upward = []
    for path in _controller_files():
        name = _module_name(path)
        if name == "controller":
            continue
        here = _room(name)
        for target in _imports(path):
            there = _room(target)
            if there == here:
                continue
            if _layer(there) > _layer(here):
                upward.append(f"{name} imports {target} (layer {_layer(there)} above {_layer(here)})")
            if any({here, there} <= peers for peers in PEERS):
                upward.append(f"{name} imports its peer {target}")
    assert upward == [], "imports against the layer order:\n" + "\n".join(upward)


def test_every_controller_room_has_a_layer() -> None:
    rooms = {_room(_module_name(p)) for p in _controller_files()} - {"controller"}
    for room in rooms:
        _layer(room)


def test_controller_has_few_top_level_modules() -> None:
    top = sorted(p.name for p in CONTROLLER.glob("*.py"))
    assert len(top) <= MAX_TOP_LEVEL_MODULES, top


@pytest.mark.parametrize("package", ["plant", "controller", "fmu", "htauv_cli", "tests", "examples", "benchmarks"])
def test_no_python_file_over_the_line_limit(package: str) -> None:
    long = [f"{p.relative_to(ROOT)}: {n}" for p in sorted((ROOT / package).rglob("*.py"))
            if "__pycache__" not in p.parts and (n := len(p.read_text().splitlines())) > MAX_LINES]
    assert long == []
