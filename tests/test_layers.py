"""The layer order of ``wrt_drake``, read from the source (ast) of every file under ``wrt_drake/``.

A *unit* is a top-level module (``poses``, ``cli``, ...) or package (``geometry``, ``systems``, ...) of
``wrt_drake``. The units stand in layers, bottom first (:data:`LAYERS`):

0. the foundations: ``poses``, ``cache``, ``typed_yaml``, ``scenario`` (plain configuration),
   ``contact_properties``, and the packages ``geometry``, ``objects``, ``robot``;
1. ``task``: WRTs, observations, goal regions (needs geometry, objects, robot);
2. ``belief``: the pose grid and the estimator (needs task's observations);
3. ``planning``: risk, lookahead search, the decision procedures (needs belief and task);
4. ``systems``, ``hardware``, ``experiments``: Drake systems, the LCM interface, campaigns;
5. ``app`` and ``cli``: the commands.

Every import of a file (at module level or inside a function, ``import_module`` of a literal name
included) may name its own unit, a unit of its own layer or a unit of a lower layer, never one of a higher
layer; and the units import one another without cycles. The science layers (0 to 3) never import pydrake.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import wrt_drake

ROOT = "wrt_drake"
PACKAGE_DIR = Path(wrt_drake.__file__).resolve().parent

LAYERS: tuple[tuple[str, ...], ...] = (
    ("determinism", "poses", "cache", "resources", "typed_yaml", "scenario", "contact_properties", "geometry", "objects",
     "robot"),
    ("task",),
    ("belief",),
    ("planning",),
    ("systems", "hardware", "experiments"),
    ("app", "cli"),
)
LAYER_OF = {unit: level for level, units in enumerate(LAYERS) for unit in units}
SCIENCE_LEVELS = range(4)  # foundations, task, belief, planning

#: Modules of the science layers allowed to import pydrake, and why.
DRAKE_ADAPTERS = {
    f"{ROOT}.robot.drake_helpers": "the Barrett models' pydrake loaders, beside the numpy description in "
                                  "robot/barrett.py; nothing in the science layers imports it",
}

#: Imports that break the order today and are removed by other parts of issue 17 (importer, imported, by what).
#: Each entry must still exist: once its import is gone, delete the entry.
PENDING: dict[tuple[str, str], str] = {}


@dataclass(frozen=True)
class Import:
    """One import in a file: ``importer`` (dotted module) imports ``imported`` (dotted) at ``path:line``."""

    importer: str
    imported: str
    path: str
    line: int

    @property
    def where(self) -> str:
        return f"{self.path}:{self.line}"


def module_name(path: Path) -> str:
    """``wrt_drake/geometry/sdf.py`` -> ``wrt_drake.geometry.sdf``; a package's ``__init__.py`` -> the package."""
    parts = (ROOT,) + path.relative_to(PACKAGE_DIR).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(dotted: str) -> bool:
    """Whether ``dotted`` names a module or package of wrt_drake (not an attribute of one)."""
    relative = Path(*dotted.split(".")[1:])
    return (PACKAGE_DIR / relative).with_suffix(".py").is_file() or (PACKAGE_DIR / relative / "__init__.py").is_file()


def _literal_prefix(node: ast.expr) -> str | None:
    """The text of a string literal, or the leading literal part of an f-string."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.JoinedStr) and node.values and isinstance(node.values[0], ast.Constant):
        return node.values[0].value
    return None


def imports_of(path: Path) -> list[tuple[str, int]]:
    """(dotted name, line) of every module ``path`` imports, anywhere in the file. ``from a import b`` names
    ``a.b`` when ``b`` is a module of wrt_drake, else ``a``; relative imports are resolved."""
    importer = module_name(path)
    package = importer if path.name == "__init__.py" else importer.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                candidate = f"{source}.{alias.name}"
                inside = source.split(".")[0] == ROOT and is_module(candidate)
                found.append((candidate if inside else source, node.lineno))
        elif (isinstance(node, ast.Call) and node.args and
              (getattr(node.func, "attr", None) == "import_module" or getattr(node.func, "id", None) == "import_module")):
            name = _literal_prefix(node.args[0])
            if name:
                found.append((name.rstrip("."), node.lineno))
    return sorted(set(found), key=lambda item: (item[1], item[0]))


def source_files() -> list[Path]:
    return sorted(PACKAGE_DIR.rglob("*.py"))


def all_imports() -> list[Import]:
    return [Import(module_name(path), name, str(path.relative_to(PACKAGE_DIR.parent)), line)
            for path in source_files() for name, line in imports_of(path)]


def unit_of(dotted: str) -> str | None:
    """The unit of a dotted wrt_drake name (None for the root package itself or a name outside wrt_drake)."""
    parts = dotted.split(".")
    return parts[1] if parts[0] == ROOT and len(parts) > 1 else None


def internal_imports() -> list[Import]:
    """Imports from one unit of wrt_drake into another, the :data:`PENDING` ones left out."""
    return [i for i in all_imports() if unit_of(i.imported) is not None and unit_of(i.importer) is not None
            and unit_of(i.imported) != unit_of(i.importer) and (i.importer, i.imported) not in PENDING]


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one unit (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


# --- the checker itself ---


def test_the_import_reader_sees_every_kind_of_import(tmp_path, monkeypatch):
    """Imports at module level and inside functions, absolute and relative, ``from wrt_drake import module``,
    ``from a.b import name`` and ``importlib.import_module`` of an f-string are all read."""
    fake = tmp_path / "wrt_drake"
    (fake / "geometry").mkdir(parents=True)
    (fake / "__init__.py").write_text("")
    (fake / "poses.py").write_text("")
    (fake / "geometry" / "__init__.py").write_text("")
    (fake / "geometry" / "sdf.py").write_text("")
    source = fake / "geometry" / "swept.py"
    source.write_text("import numpy\nfrom wrt_drake import poses\nfrom . import sdf\nfrom .sdf import grid\n"
                      "def f():\n    from wrt_drake.belief.grid import Belief\n    import wrt_drake.task.paths\n"
                      "    importlib.import_module(f'wrt_drake.app.{name}')\n")
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE_DIR", fake)
    assert module_name(source) == "wrt_drake.geometry.swept"
    assert module_name(fake / "geometry" / "__init__.py") == "wrt_drake.geometry"
    assert imports_of(source) == [("numpy", 1), ("wrt_drake.poses", 2), ("wrt_drake.geometry.sdf", 3),
                                  ("wrt_drake.geometry.sdf", 4), ("wrt_drake.belief.grid", 6),
                                  ("wrt_drake.task.paths", 7), ("wrt_drake.app", 8)]


def test_cycles_are_found_and_acyclic_graphs_pass():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "d": {"a", "c"}}) == []


# --- the tree ---


def test_every_unit_has_a_layer():
    units = {unit_of(module_name(path)) for path in source_files()} - {None}
    assert units - set(LAYER_OF) == set(), "place these in LAYERS"
    assert set(LAYER_OF) - units == set(), "LAYERS names units that do not exist"


def test_the_root_package_imports_nothing_of_its_own_but_the_numerics_pin():
    """Only ``determinism``, which pins BLAS before numpy loads and imports nothing of the package."""
    assert [name for name, _ in imports_of(PACKAGE_DIR / "__init__.py")
            if name.split(".")[0] == ROOT] == [f"{ROOT}.determinism"]
    assert [name for name, _ in imports_of(PACKAGE_DIR / "determinism.py") if name.split(".")[0] == ROOT] == []


def test_no_module_imports_a_higher_layer():
    upward = [f"{i.where}: {i.importer} (layer {LAYER_OF[unit_of(i.importer)]}) imports {i.imported} "
              f"(layer {LAYER_OF[unit_of(i.imported)]})" for i in internal_imports()
              if LAYER_OF[unit_of(i.imported)] > LAYER_OF[unit_of(i.importer)]]
    assert upward == [], "\n".join(upward)


def test_no_import_cycles_between_units():
    edges: dict[str, set[str]] = {}
    for i in internal_imports():
        edges.setdefault(unit_of(i.importer), set()).add(unit_of(i.imported))
    found = cycles(edges)
    detail = [f"{i.where}: {i.importer} imports {i.imported}" for i in internal_imports()
              if any(unit_of(i.importer) in c and unit_of(i.imported) in c for c in found)]
    assert found == [], "\n".join(detail)


def test_each_pending_exception_still_exists():
    """An exception whose import is gone must leave :data:`PENDING` (it would hide a new one)."""
    present = {(i.importer, i.imported) for i in all_imports()}
    gone = sorted(set(PENDING) - present)
    assert not gone, f"delete {gone} from PENDING"


# --- pydrake ---


def science_modules() -> list[str]:
    """Every module of the science layers, found by walking the package."""
    return sorted(module_name(path) for path in source_files()
                  if unit_of(module_name(path)) is not None and LAYER_OF[unit_of(module_name(path))] in SCIENCE_LEVELS
                  and module_name(path) not in DRAKE_ADAPTERS)


def test_the_science_layers_cover_the_expected_packages():
    units = {unit_of(m) for m in science_modules()}
    assert {"geometry", "objects", "robot", "task", "belief", "planning", "poses", "scenario"} <= units
    assert units.isdisjoint({"systems", "hardware", "experiments", "app", "cli"})


def test_science_layers_do_not_mention_pydrake_in_an_import():
    offenders = [f"{i.where}: {i.importer} imports {i.imported}" for i in all_imports()
                 if i.importer in science_modules() and i.imported.split(".")[0] == "pydrake"]
    assert offenders == [], "\n".join(offenders)


def test_science_layers_do_not_import_pydrake():
    """Importing every science module (and all it imports in turn) loads no pydrake module."""
    modules = science_modules()
    code = ("import sys\n" + "".join(f"import {m}\n" for m in modules)
            + "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pydrake'))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", f"pydrake was imported: {out}"


@pytest.mark.parametrize("adapter", sorted(DRAKE_ADAPTERS))
def test_each_drake_adapter_exists_and_is_not_imported_by_the_science_layers(adapter):
    assert adapter in {module_name(path) for path in source_files()}, f"delete {adapter} from DRAKE_ADAPTERS"
    users = [i.where for i in all_imports() if i.imported == adapter and i.importer in science_modules()]
    assert users == []


def test_the_systems_layer_does_use_drake():
    out = subprocess.run([sys.executable, "-c", "import sys, wrt_drake.systems.station\n"
                          "print('pydrake' in sys.modules)"], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "True"
