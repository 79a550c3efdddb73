"""The package's layout, read from the source with ``ast`` (nothing of spectral_jax imported).

Layers, bottom to top (a module may import its own layer and those below it, never above):

    top-level helpers (spectral_jax/_grid.py, _lazy.py, _limits.py, _compiled.py, _cache.py)
    → datasets → colorimetry → filters → representations → evaluation → solvers
    → the facade (spectral_jax/__init__.py) → render → study → planner → cli

and, outside the package, ``benchmarks/`` (``make bench``) on public names only.

``render`` (the Mitsuba bridge) sits below ``study``: the study's ``render:`` section
(config keys, render.csv, its figures) is part of the study and calls the bridge, and the
bridge knows nothing of studies.

Every import counts, module-level and function-local alike (also those under
``if TYPE_CHECKING``): a function-local import defers the cost, not the dependency, so a
cycle or an upward import through one is still a tangle a reader has to follow. The implicit
import of a module's parent packages is not an edge (Python runs ``a/__init__.py`` before
``a.b`` either way). ``from P import name`` is an edge to the submodule of ``P`` that
defines ``name`` (read from the package's ``from .x import`` lines and its lazy ``_NAMES``
map) and to ``P`` itself.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from functools import cache
from pathlib import Path

PACKAGE = "spectral_jax"
ROOT = Path(__file__).resolve().parent.parent / PACKAGE
#: applications outside the package: they may import only its public names
OUTSIDE = (ROOT.parent / "benchmarks",)

#: package (first name below spectral_jax) → layer; the top-level helper modules are 0
LAYERS = {
    "datasets": 1,
    "colorimetry": 2,
    "filters": 3,
    "representations": 4,
    "evaluation": 5,
    "solvers": 6,
    "": 7,  # the facade, spectral_jax/__init__.py
    "render": 8,
    "study": 9,
    "planner": 10,
    "cli": 11,
}
TOP_LEVEL_HELPERS = ("_cache", "_compiled", "_grid", "_lazy", "_limits")
#: the one module that imports by name: PEP 562 lazy exports of a package's own submodules
LAZY_LOADER = f"{PACKAGE}._lazy"


@cache
def modules() -> dict[str, Path]:
    """Dotted module name → file, for every module of the package."""
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = (PACKAGE, *path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def is_package(name: str) -> bool:
    return modules()[name].name == "__init__.py"


@cache
def tree(name: str) -> ast.Module:
    return ast.parse(modules()[name].read_text(encoding="utf-8"))


def absolute(name: str, node: ast.ImportFrom) -> str:
    """The absolute module an ``ImportFrom`` in module ``name`` reads from."""
    if not node.level:
        return node.module or ""
    base = name.split(".") if is_package(name) else name.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, *([node.module] if node.module else [])])


@cache
def package_names(package: str) -> dict[str, str]:
    """Public name → the submodule of ``package`` that defines it: the package's relative
    ``from .x import name`` lines and its lazy ``_NAMES = {name: "x", ...}`` map."""
    names: dict[str, str] = {}
    for node in tree(package).body:
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            for alias in node.names:
                names[alias.asname or alias.name] = f"{package}.{node.module}"
        targets = []
        if isinstance(node, ast.Assign):
            targets, value = node.targets, node.value
        elif isinstance(node, ast.AnnAssign):
            targets, value = [node.target], node.value
        if any(isinstance(t, ast.Name) and t.id == "_NAMES" for t in targets):
            assert isinstance(value, ast.Dict), f"{package}._NAMES is not a dict literal"
            for key, sub in zip(value.keys, value.values, strict=True):
                if key is None:  # **dict.fromkeys((names...), "sub")
                    keys, sub = sub.args
                    for k in keys.elts:
                        names[k.value] = f"{package}.{sub.value}"
                else:
                    names[key.value] = f"{package}.{sub.value}"
    return names


def imports(name: str) -> Iterator[tuple[int, str, str | None, bool]]:
    """``(line, target module, imported name or None, function-local)`` for every import of
    a spectral_jax module in module ``name``."""
    local = set()
    for node in ast.walk(tree(name)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            local.update(
                id(n) for n in ast.walk(node) if isinstance(n, ast.Import | ast.ImportFrom)
            )
    for node in ast.walk(tree(name)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == PACKAGE:
                    yield node.lineno, alias.name, None, id(node) in local
        elif isinstance(node, ast.ImportFrom):
            target = absolute(name, node)
            if target.split(".")[0] == PACKAGE:
                for alias in node.names:
                    yield node.lineno, target, alias.name, id(node) in local


def edges(name: str) -> Iterator[tuple[int, str, bool]]:
    """``(line, module depended on, function-local)`` for module ``name``."""
    known = modules()
    for line, target, imported, local in imports(name):
        assert target in known, f"{name}:{line} imports {target}, which does not exist"
        yield line, target, local
        if imported is None:
            continue
        sub = f"{target}.{imported}"
        if sub in known:
            yield line, sub, local
        elif is_package(target) and imported in package_names(target):
            yield line, package_names(target)[imported], local


def layer(name: str) -> int:
    parts = name.split(".")
    if len(parts) == 1:
        return LAYERS[""]
    if parts[1] in TOP_LEVEL_HELPERS:
        return 0
    return LAYERS[parts[1]]


def graph() -> dict[str, set[str]]:
    return {name: {t for _, t, _ in edges(name) if t != name} for name in modules()}


def cycles() -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    g = graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(g[v]):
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
                out.append(sorted(component))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def upward_imports() -> list[str]:
    found = (
        f"{name}:{line} → {target} (layer {layer(name)} imports layer {layer(target)})"
        for name in modules()
        for line, target, _ in edges(name)
        if layer(target) > layer(name)
    )
    return list(dict.fromkeys(found))


def private_owner(target: str) -> str | None:
    """The package a private module belongs to (``a.b`` for ``a.b._c`` or ``a.b._c.d``)."""
    parts = target.split(".")
    for i, part in enumerate(parts):
        if part.startswith("_"):
            return ".".join(parts[:i])
    return None


def private_imports() -> list[str]:
    """Imports of another package's private module, or of a private name from another
    package (``from spectral_jax.filters._resample import x``, ``from
    spectral_jax.representations.point import _helper`` outside those packages)."""
    out = []
    for name in modules():
        for line, target, imported, _ in imports(name):
            owner = private_owner(target)
            if owner is not None and not (name + ".").startswith(owner + "."):
                out.append(f"{name}:{line} imports {target}")
            owner = target if is_package(target) else target.rsplit(".", 1)[0]
            if (
                imported is not None
                and imported.startswith("_")
                and f"{target}.{imported}" not in modules()
                and not (name + ".").startswith(owner + ".")
            ):
                out.append(f"{name}:{line} imports the private name {imported} of {target}")
    return list(dict.fromkeys(out))


def loads_by_name() -> list[str]:
    """Calls of ``importlib.import_module`` / ``__import__`` outside the lazy-export helper."""
    out = []
    for name in modules():
        if name == LAZY_LOADER:
            continue
        for node in ast.walk(tree(name)):
            if isinstance(node, ast.Call):
                f = node.func
                called = (
                    f.attr
                    if isinstance(f, ast.Attribute)
                    else f.id
                    if isinstance(f, ast.Name)
                    else ""
                )
                if called in ("import_module", "__import__"):
                    out.append(f"{name}:{node.lineno} calls {called}")
    return out


def test_the_graph_is_read() -> None:
    # the checks below are only as good as the graph: it must see the package's real edges
    g = graph()
    assert len(modules()) > 50
    assert "spectral_jax.filters._spec" in g["spectral_jax.representations._options"]
    assert "spectral_jax.evaluation._evaluate" in g["spectral_jax.solvers._objective"]
    assert package_names("spectral_jax.filters")["kernel_mitchell"].endswith("._kernels")
    assert package_names("spectral_jax.solvers")["tune"] == "spectral_jax.solvers._tune"


def test_no_import_cycles() -> None:
    assert cycles() == []


def test_no_upward_imports() -> None:
    assert set(LAYERS) | {""} >= {n.split(".")[1] for n in modules() if "." in n} - set(
        TOP_LEVEL_HELPERS
    )
    assert upward_imports() == []


def test_no_private_imports_across_packages() -> None:
    assert private_imports() == []


def outside_private_imports() -> list[str]:
    """Imports, in the files of :data:`OUTSIDE`, of a private spectral_jax module or name."""
    out = []
    for folder in OUTSIDE:
        for path in sorted(folder.rglob("*.py")):
            where = path.relative_to(ROOT.parent).as_posix()
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Import):
                    found = [(a.name, None) for a in node.names]
                elif isinstance(node, ast.ImportFrom) and not node.level:
                    found = [(node.module or "", a.name) for a in node.names]
                else:
                    continue
                for target, imported in found:
                    if target.split(".")[0] != PACKAGE:
                        continue
                    assert target in modules(), f"{where}:{node.lineno}: no module {target}"
                    if private_owner(target) is not None:
                        out.append(f"{where}:{node.lineno} imports {target}")
                    if imported is not None and imported.startswith("_"):
                        out.append(f"{where}:{node.lineno} imports {imported} of {target}")
    return out


def test_outside_the_package_only_public_names() -> None:
    assert any(f.is_dir() for f in OUTSIDE)
    assert outside_private_imports() == []


def test_no_loading_by_name() -> None:
    assert loads_by_name() == []


if __name__ == "__main__":  # counts, for the record: python tests/test_layering.py
    found = cycles()
    print(f"cycles: {len(found)}")
    for c in found:
        print("  ", " ↔ ".join(c))
    for title, rows in (
        ("upward imports", upward_imports()),
        ("private cross-package imports", private_imports()),
        ("loads by name", loads_by_name()),
        ("private imports from outside the package", outside_private_imports()),
    ):
        print(f"{title}: {len(rows)}")
        for row in rows:
            print("  ", row)
    local = sum(1 for name in modules() for *_, loc in imports(name) if loc)
    print(f"function-local imports of spectral_jax names: {local}")
