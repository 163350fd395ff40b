"""The floor plan's rules (docs/architecture.md), read from the code's own imports.

Every ``import`` and ``from ... import`` of ``acg_core`` and the plugin packages counts, the
ones inside functions included. The rules:

- no import circles between files (a package's face importing its own modules is not one);
- no underscored name imported from another file (a private name stays in its file);
- the rooms only look down (``LAYERS``);
- nothing inside acg imports a deprecated path kept for one release (``SHIMS``);
- a plugin imports from ``acg_core`` only the plugin SDK (``SDK``), and another plugin only
  where the dependency is declared (``PLUGIN_DEPENDS``, stated in docs/architecture.md).

The checker is tested on small trees written here first, so that each rule can fail.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# rank of each room of acg_core: a module may import its own room and rooms of lower rank
LAYERS: dict[str, int] = {
    "": 0,  # the ground vocabulary and the plugin SDK: task, errors, interfaces, ...
    "plugin": 0,
    "testing": 0,
    "config": 1,
    "results": 1,
    "envs": 1,
    "events": 2,
    "storage": 3,
    "execution": 4,
    "evaluation": 5,
    "session": 6,
    "tui": 7,
    "report": 7,
    "cli": 8,
}
# modules whose rank is their own, not their room's: the test kit drives the CLI
MODULE_LAYERS = {"acg_core.testing.kit": 9}
SHIMS = {"acg_core.run", "acg_core.directory", "acg_core.environment"}
SDK = {
    "acg_core.curricula",
    "acg_core.decision",
    "acg_core.errors",
    "acg_core.files",
    "acg_core.finite_env",
    "acg_core.functional",
    "acg_core.interfaces",
    "acg_core.methods",
    "acg_core.outcomes",
    "acg_core.plugin",
    "acg_core.seeding",
    "acg_core.task",
    "acg_core.testing",
    "acg_core.validate",
}
# plugin module -> the plugins it may import (docs/architecture.md, "Plugins"): acg_batched's
# one door to acg_sb3, whose evaluation rule, option defaults and policy zips it shares
PLUGIN_DEPENDS: dict[str, set[str]] = {"acg_batched.sb3": {"acg_sb3"}}


@dataclass
class Tree:
    """The modules of some top-level packages and the imports between them."""

    files: dict[str, Path]
    imports: dict[str, set[str]] = field(default_factory=dict)
    private: list[tuple[str, str, str]] = field(default_factory=list)


def read_tree(root: Path, tops: list[str]) -> Tree:
    files: dict[str, Path] = {}
    for top in tops:
        for path in sorted((root / top).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[0] == "plugins":
                parts = parts[1:]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            files[".".join(parts)] = path
    tree = Tree(files)
    for name, path in files.items():
        tree.imports[name] = set()
        _read_imports(tree, name, path)
    return tree


def _module_of(name: str, files: dict[str, Path]) -> str | None:
    while name:
        if name in files:
            return name
        name = name.rpartition(".")[0]
    return None


def _read_imports(tree: Tree, name: str, path: Path) -> None:
    is_package = path.name == "__init__.py"
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                _add(tree, name, _module_of(alias.name, tree.files))
        elif isinstance(node, ast.ImportFrom):
            source = node.module or ""
            if node.level:
                parts = name.split(".")
                base = parts[: len(parts) - node.level + (1 if is_package else 0)]
                source = ".".join([*base, *([node.module] if node.module else [])])
            for alias in node.names:
                full = f"{source}.{alias.name}"
                target = full if full in tree.files else _module_of(source, tree.files)
                _add(tree, name, target)
                private = alias.name.startswith("_") and not alias.name.startswith("__")
                if target and target != name and private and full not in tree.files:
                    tree.private.append((name, target, alias.name))


def _add(tree: Tree, name: str, target: str | None) -> None:
    # a package's face handing on its own modules' names is not an edge of a circle
    if target and target != name and not target.startswith(name + "."):
        tree.imports[name].add(target)


def circles(tree: Tree) -> list[list[str]]:
    """Strongly connected groups of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(tree.imports[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in sorted(tree.imports):
        if v not in index:
            visit(v)
    return found


def rank(module: str) -> int | None:
    """The layer of an acg_core module (None: not in acg_core)."""
    if module in MODULE_LAYERS:
        return MODULE_LAYERS[module]
    parts = module.split(".")
    if parts[0] != "acg_core":
        return None
    if module in SHIMS:
        return max(LAYERS.values())
    room = parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS) else ""
    return LAYERS.get(room, 0)


def upward(tree: Tree) -> list[str]:
    out = []
    for m, targets in sorted(tree.imports.items()):
        mine = rank(m)
        for t in sorted(targets):
            theirs = rank(t)
            if mine is not None and theirs is not None and theirs > mine:
                out.append(f"{m} (layer {mine}) imports {t} (layer {theirs})")
    return out


def plugin_findings(tree: Tree) -> list[str]:
    plugins = {m.split(".")[0] for m in tree.files if not m.startswith("acg_core")}
    out = []
    for m, targets in sorted(tree.imports.items()):
        top = m.split(".")[0]
        if top not in plugins:
            continue
        for t in sorted(targets):
            t_top = t.split(".")[0]
            if t_top == "acg_core" and not any(t == s or t.startswith(s + ".") for s in SDK):
                out.append(f"{m} imports {t}, which is not the plugin SDK")
            elif t_top in plugins and t_top != top and t_top not in PLUGIN_DEPENDS.get(m, set()):
                out.append(f"{m} imports {t}: an undeclared plugin dependency")
    return out


@pytest.fixture(scope="module")
def tree() -> Tree:
    return read_tree(ROOT, ["acg_core", "plugins"])


# -- the rules on acg itself ------------------------------------------------------------------
def test_no_import_circles(tree):
    assert circles(tree) == []


def test_no_private_name_crosses_a_file(tree):
    assert [f"{m} imports {n} from {t}" for m, t, n in tree.private] == []


def test_the_rooms_only_look_down(tree):
    assert upward(tree) == []


def test_nothing_inside_imports_a_deprecated_path(tree):
    users = sorted(m for m, ts in tree.imports.items() for t in ts if t in SHIMS)
    assert users == []


def test_plugins_import_the_sdk_and_declared_plugins_only(tree):
    assert plugin_findings(tree) == []


def test_every_declared_plugin_dependency_is_documented():
    docs = (ROOT / "docs" / "architecture.md").read_text()
    for module, needs in PLUGIN_DEPENDS.items():
        for other in needs:
            assert f"`{module}` → `{other}`" in docs, (module, other)


def test_every_room_is_declared_and_has_a_face_that_only_hands_names_on():
    rooms = sorted(p.name for p in (ROOT / "acg_core").iterdir() if (p / "__init__.py").exists())
    assert set(rooms) <= set(LAYERS), sorted(set(rooms) - set(LAYERS))
    for room in rooms:
        face = ROOT / "acg_core" / room / "__init__.py"
        body = ast.parse(face.read_text()).body
        kinds = {type(n).__name__ for n in body}
        # a docstring, imports, __all__ (the plugin SDK's face also declares its markers)
        allowed = {"Expr", "ImportFrom", "Import", "Assign", "AnnAssign"}
        assert kinds <= allowed or room == "plugin", (room, kinds - allowed)


def test_the_top_level_holds_the_ground_only():
    names = sorted(p.stem for p in (ROOT / "acg_core").glob("*.py") if p.stem != "__init__")
    ground = {s.split(".")[1] for s in SDK if s.count(".") == 1} | {"events", "formatting"}
    shims = {s.split(".")[1] for s in SHIMS}
    assert set(names) <= ground | shims, sorted(set(names) - ground - shims)


# -- the checker itself, on trees written here ------------------------------------------------
def _write(root: Path, files: dict[str, str]) -> Tree:
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return read_tree(root, sorted({rel.split("/")[0] for rel in files}))


def test_the_checker_sees_a_lazy_circle_and_a_private_name(tmp_path):
    t = _write(
        tmp_path,
        {
            "pkg/__init__.py": "from pkg.a import A\n",
            "pkg/a.py": "from pkg.b import _helper\nA = 1\n",
            "pkg/b.py": "def _helper():\n    from pkg import a\n    return a\n",
        },
    )
    assert circles(t) == [["pkg.a", "pkg.b"]]
    assert t.private == [("pkg.a", "pkg.b", "_helper")]


def test_the_checker_reads_relative_imports_and_ignores_a_face(tmp_path):
    t = _write(
        tmp_path,
        {
            "pkg/__init__.py": "from .a import A\n",
            "pkg/a.py": "from . import b\nA = 1\n",
            "pkg/b.py": "from ._c import C\n",
            "pkg/_c.py": "C = 1\n",
        },
    )
    assert circles(t) == []
    assert t.imports["pkg.a"] == {"pkg.b"}
    assert t.imports["pkg.b"] == {"pkg._c"}
    assert t.private == []  # a private module imported by its package is not a private name


def test_the_checker_sees_a_room_looking_up_and_a_plugin_outside_the_sdk(tmp_path):
    t = _write(
        tmp_path,
        {
            "acg_core/__init__.py": "",
            "acg_core/task.py": "",
            "acg_core/storage/__init__.py": "",
            "acg_core/storage/store.py": "from acg_core.session.run import run\n",
            "acg_core/session/__init__.py": "",
            "acg_core/session/run.py": "run = 1\n",
            "plugins/acg_x/__init__.py": "from acg_core.storage.store import S\nimport acg_y\n",
            "plugins/acg_y/__init__.py": "from acg_core.task import Task\n",
        },
    )
    assert upward(t) == ["acg_core.storage.store (layer 3) imports acg_core.session.run (layer 6)"]
    assert plugin_findings(t) == [
        "acg_x imports acg_core.storage.store, which is not the plugin SDK",
        "acg_x imports acg_y: an undeclared plugin dependency",
    ]
