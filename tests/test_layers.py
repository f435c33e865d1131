"""The package's layers point one way: every module's imports, read with ``ast``, checked against the
layer map of docs/architecture.md.

Fails on an import cycle between modules (deferred imports inside functions and ``TYPE_CHECKING``
imports count: a deferred import must not hide a cycle), on an import that climbs a layer, and on a
private name (``_x``) imported from another package.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "srlvic"

# (module prefix, rank): a module may import modules of a lower rank, or of its own prefix (its own
# package). The longest matching prefix decides. Mirrors docs/architecture.md.
LAYERS: tuple[tuple[str, float], ...] = (
    ("srlvic", 0.0),  # the root package: __version__ only
    ("srlvic.errors", 0.0),
    ("srlvic.units", 0.0),
    ("srlvic.parameters", 0.0),
    ("srlvic.numba_cache", 0.0),
    ("srlvic.model", 1.0),
    ("srlvic.gait.recording", 2.0),
    ("srlvic.gait.shared", 2.0),
    ("srlvic.gait.signal", 2.1),
    ("srlvic.gait.io", 2.2),
    ("srlvic.gait.reference", 2.3),
    ("srlvic.gait.config", 2.4),
    ("srlvic.gait", 2.5),
    ("srlvic.control", 3.0),
    ("srlvic.learn", 4.0),
    ("srlvic.sim", 5.0),
    ("srlvic.runtime", 6.0),
    ("srlvic.experiment", 7.0),
    ("srlvic.envs", 8.0),
    ("srlvic.cli", 9.0),
)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def layer_of(module: str) -> tuple[str, float]:
    best = ("", -1.0)
    for prefix, rank in LAYERS:
        if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > len(best[0]):
            best = (prefix, rank)
    if best[1] < 0:
        raise AssertionError(f"{module} is in no layer: add it to LAYERS and docs/architecture.md")
    return best


def package_of(module: str) -> str:
    """The package a module belongs to (a package's ``__init__`` belongs to itself)."""
    if (SRC.parent / module.replace(".", "/") / "__init__.py").exists():
        return module
    return module.rpartition(".")[0]


def imports_of(module: str) -> list[tuple[str, str | None, int]]:
    """``(imported module, imported name or None, line)`` for every srlvic import in ``module``."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(), filename=str(path))
    is_pkg = path.name == "__init__.py"
    out: list[tuple[str, str | None, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "srlvic":
                    out.append((alias.name, None, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_pkg else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            if target.split(".")[0] != "srlvic":
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in MODULES:  # `from package import submodule`
                    out.append((sub, None, node.lineno))
                else:
                    out.append((target, alias.name, node.lineno))
    return out


GRAPH = {m: sorted({t for t, _, _ in imports_of(m) if t in MODULES and t != m}) for m in MODULES}


def test_every_module_has_a_layer() -> None:
    for module in MODULES:
        layer_of(module)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_do_not_climb_a_layer(module: str) -> None:
    prefix, rank = layer_of(module)
    for target, _, line in imports_of(module):
        if target not in MODULES:
            continue
        t_prefix, t_rank = layer_of(target)
        if t_prefix == prefix:
            continue
        assert t_rank < rank, (
            f"{MODULES[module].relative_to(SRC.parent)}:{line}: {module} (layer {prefix}) imports "
            f"{target} (layer {t_prefix}), which is not below it"
        )


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_name_from_another_package(module: str) -> None:
    own = package_of(module)
    for target, name, line in imports_of(module):
        private_module = any(p.startswith("_") and p != "__init__" for p in target.split("."))
        private_name = name is not None and name.startswith("_") and name != "__version__"
        if not (private_module or private_name):
            continue
        assert package_of(target) == own, (
            f"{MODULES[module].relative_to(SRC.parent)}:{line}: {module} imports the private "
            f"{target}{'.' + name if name else ''} from another package"
        )


def _cycles(graph: dict[str, list[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles() -> None:
    assert _cycles(GRAPH) == []


def test_the_cycle_finder_finds_a_cycle() -> None:
    graph = {"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}
    assert _cycles(graph) == [["a", "b", "c"]]
