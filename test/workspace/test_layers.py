"""The layers of the house (docs/architecture.md): who may import whom.

Every import statement of the two Python packages is read from the source (module level,
inside functions and under ``TYPE_CHECKING`` alike), so a lazy import that breaks the
direction fails here too. :data:`LAYERS` is the picture of docs/architecture.md, lowest
first: a layer imports only layers below it, a pure layer (no rclpy) only pure layers, and
no two modules import each other, directly or round a loop. A fresh interpreter then checks
that importing every module of a pure layer loads no rclpy and no message package.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from rins_testing import REPO_ROOT

SRC = REPO_ROOT / "src"
PACKAGES = ("rins_sim", "rins_nav")
ROS_PACKAGES = ("rclpy", "rins_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs",
                "diagnostic_msgs", "rosgraph_msgs", "std_msgs", "builtin_interfaces")


@dataclass(frozen=True)
class Layer:
    """One layer: the modules whose dotted name is ``prefix`` or starts with ``prefix.``."""

    prefixes: tuple[str, ...]
    pure: bool
    """True: numpy, numba, mcap, rosbags, Dask, matplotlib; never rclpy or message types."""


#: The layers of docs/architecture.md, lowest first.
LAYERS: tuple[Layer, ...] = (
    Layer(("rins_sim", "rins_sim.errors"), pure=True),
    Layer(("rins_sim.world",), pure=True),
    Layer(("rins_sim.wire",), pure=True),
    Layer(("rins_sim.ros",), pure=False),
    Layer(("rins_sim.nodes",), pure=False),
    Layer(("rins_nav", "rins_nav.interrupt"), pure=True),
    Layer(("rins_nav.core",), pure=True),
    Layer(("rins_nav.bag",), pure=True),
    Layer(("rins_nav.report",), pure=True),
    Layer(("rins_nav.campaign",), pure=True),
    Layer(("rins_nav.nodes",), pure=False),
    Layer(("rins_nav.live",), pure=False),
    Layer(("rins_nav.verbs",), pure=False),
    Layer(("rins_nav.cli",), pure=False),
)


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        root = SRC / pkg
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def layer_of(module: str) -> int:
    """Index in :data:`LAYERS` of the layer holding ``module`` (the longest prefix wins)."""
    best, best_len = -1, -1
    for i, layer in enumerate(LAYERS):
        for p in layer.prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best_len:
                best, best_len = i, len(p)
    return best


def imports_of(module: str) -> list[tuple[str, int]]:
    """Every module ``module`` imports (absolute dotted names) with the line of the import."""
    path = MODULES[module]
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                here = module.split(".") if is_pkg else module.split(".")[:-1]
                here = here[:len(here) - node.level + 1]
                base = ".".join(here + ([base] if base else []))
            out.append((base, node.lineno))
            for a in node.names:  # ``from pkg import submodule``
                if f"{base}.{a.name}" in MODULES:
                    out.append((f"{base}.{a.name}", node.lineno))
    return out


def _ours(name: str) -> str | None:
    """The module of ours that ``name`` is, or is inside (None for a third-party module)."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def test_every_module_is_in_a_layer():
    lost = [m for m in MODULES if layer_of(m) < 0]
    assert not lost, f"modules in no layer of LAYERS (add the folder to docs/architecture.md " \
                     f"and to LAYERS): {lost}"


def test_imports_point_down_the_layers():
    bad = []
    for module in MODULES:
        mine = layer_of(module)
        for name, line in imports_of(module):
            where = f"{MODULES[module].relative_to(REPO_ROOT)}:{line}"
            if LAYERS[mine].pure and name.split(".")[0] in ROS_PACKAGES:
                bad.append(f"{where}: the pure layer of {module} imports {name}")
                continue
            target = _ours(name)
            if target is None:
                continue
            theirs = layer_of(target)
            if theirs > mine:
                bad.append(f"{where}: {module} imports {target}, a layer above it")
            elif LAYERS[mine].pure and not LAYERS[theirs].pure:
                bad.append(f"{where}: {module} (pure) imports {target} (ROS adapters)")
    assert not bad, "imports against docs/architecture.md:\n" + "\n".join(bad)


def test_no_import_cycles():
    edges = {m: sorted({t for n, _ in imports_of(m) if (t := _ours(n)) and t != m})
             for m in MODULES}
    # an import of a.b.c runs a/__init__ and a/b/__init__ too
    for m in MODULES:
        for t in list(edges[m]):
            parent = t.rpartition(".")[0]
            while parent and parent in MODULES and not m.startswith(parent + ".") \
                    and m != parent:
                edges[m].append(parent)
                parent = parent.rpartition(".")[0]
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in MODULES:
        if v not in index:
            visit(v)
    assert not cycles, f"modules that import each other (round a loop): {cycles}"


def doc_tree_paths(doc: str) -> list[str]:
    """The paths of the tree in docs/architecture.md's first code block.

    A line starting with ``name/`` opens a folder (its children are indented deeper), a line
    starting with ``name.py`` names a module of the folder it is indented under; the rest of
    a line is its description.
    """
    tree = doc.split("```", 2)[1]
    stack: list[tuple[int, str]] = []
    out = []
    for line in tree.splitlines():
        m = re.match(r"^( *)([\w./-]+(?:/|\.py))(?:\s|$)", line)
        if not m:
            continue
        indent, token = len(m.group(1)), m.group(2)
        while stack and stack[-1][0] >= indent:
            stack.pop()
        path = "".join(folder for _, folder in stack) + token
        out.append(path)
        if token.endswith("/"):
            stack.append((indent, token))
    return out


def test_architecture_names_every_folder_and_module():
    """docs/architecture.md's tree names every module and folder of the packages once."""
    named = doc_tree_paths((REPO_ROOT / "docs" / "architecture.md").read_text(encoding="utf-8"))
    real = set()
    for path in MODULES.values():
        rel = path.relative_to(REPO_ROOT).as_posix()
        real.add(rel.removesuffix("__init__.py") if path.name == "__init__.py" else rel)
    twice = sorted({p for p in named if named.count(p) > 1 and p in real})
    missing = sorted(real - set(named))
    gone = sorted(p for p in set(named) - real if p.endswith(".py"))
    assert not missing, f"docs/architecture.md's tree does not name: {missing}"
    assert not twice, f"docs/architecture.md's tree names these more than once: {twice}"
    assert not gone, f"docs/architecture.md's tree names modules that do not exist: {gone}"


PURE = [p for layer in LAYERS if layer.pure for p in layer.prefixes
        if p not in PACKAGES]


@pytest.mark.parametrize("prefix", PURE)
def test_pure_layer_imports_no_rclpy(prefix):
    mods = [m for m in MODULES if (m == prefix or m.startswith(prefix + "."))
            and layer_of(m) == layer_of(prefix)]
    assert mods, prefix
    code = ("import sys\n" + "".join(f"import {m}\n" for m in mods)
            + f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {ROS_PACKAGES!r})\n"
              "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=180)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"{prefix} pulls in {out.stdout.strip()}"
