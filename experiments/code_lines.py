"""Count code lines per package of spectral_jax: the science core against the application.

    python experiments/code_lines.py [ROOT]

A code line is a physical line that carries at least one token other than a comment, a
newline or indentation, and is not part of a docstring (a string expression that is the
first statement of a module, class or function). Blank lines, comment lines and docstrings do
not count; a line holding code and a trailing comment counts once.

Packages: ``datasets``, ``colorimetry``, ``filters``, ``representations``, ``evaluation``,
``solvers`` are the science core; ``study``, ``planner``, ``render``, ``cli`` and the
top-level modules (``spectral_jax/*.py`` other than ``cli.py``) are the application. The
script prints a markdown table and the ratio application / core (issue 22 asks for ≤ 0.75).
The benchmarks (``benchmarks/``, ``make bench``) are outside the package and in neither
total; a line after the table gives their size.
"""

from __future__ import annotations

import argparse
import ast
import io
import tokenize
from pathlib import Path

CORE = ("datasets", "colorimetry", "filters", "representations", "evaluation", "solvers")
APPLICATION = ("study", "planner", "render", "cli", "top-level")
#: folders of the repository outside the package, reported apart (in no total)
OUTSIDE = ("benchmarks",)

_SKIP = {
    tokenize.COMMENT,
    tokenize.NL,
    tokenize.NEWLINE,
    tokenize.INDENT,
    tokenize.DEDENT,
    tokenize.ENCODING,
    tokenize.ENDMARKER,
}


def _docstring_lines(tree: ast.AST) -> set[int]:
    """Line numbers covered by docstrings (first-statement string constants)."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
            and node.body
        ):
            first = node.body[0]
            if (
                isinstance(first, ast.Expr)
                and isinstance(first.value, ast.Constant)
                and isinstance(first.value.value, str)
            ):
                lines.update(range(first.lineno, first.end_lineno + 1))
    return lines


def code_lines(source: str) -> int:
    """Number of code lines of ``source`` (module docstring above says which count)."""
    docstrings = _docstring_lines(ast.parse(source))
    lines: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type in _SKIP:
            continue
        for line in range(tok.start[0], tok.end[0] + 1):
            if line not in docstrings:
                lines.add(line)
    return len(lines)


def package_of(path: Path, package_root: Path) -> str:
    """The row a file of ``spectral_jax`` is counted under."""
    parts = path.relative_to(package_root).parts
    if len(parts) > 1:
        return parts[0]
    stem = path.stem
    return stem if stem == "cli" else "top-level"


def count(package_root: Path) -> dict[str, tuple[int, int]]:
    """package → (files, code lines)."""
    rows: dict[str, list[int]] = {}
    for path in sorted(package_root.rglob("*.py")):
        row = rows.setdefault(package_of(path, package_root), [0, 0])
        row[0] += 1
        row[1] += code_lines(path.read_text(encoding="utf-8"))
    return {name: (files, lines) for name, (files, lines) in rows.items()}


def table(rows: dict[str, tuple[int, int]]) -> str:
    """The markdown table, core first, with subtotals and the ratio."""
    out = ["| layer | package | files | code lines |", "| --- | --- | ---: | ---: |"]
    totals = {}
    for layer, names in (("core", CORE), ("application", APPLICATION)):
        total = 0
        for name in names:
            files, lines = rows.get(name, (0, 0))
            total += lines
            out.append(f"| {layer} | {name} | {files} | {lines} |")
        out.append(f"| **{layer}** | **total** | | **{total}** |")
        totals[layer] = total
    unknown = sorted(set(rows) - set(CORE) - set(APPLICATION))
    for name in unknown:
        out.append(f"| ? | {name} | {rows[name][0]} | {rows[name][1]} |")
    ratio = totals["application"] / totals["core"] if totals["core"] else float("nan")
    out.append("")
    out.append(f"application / core = {totals['application']} / {totals['core']} = {ratio:.2f}")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "root",
        nargs="?",
        type=Path,
        default=Path(__file__).resolve().parent.parent,
        help="repository root (default: this checkout)",
    )
    args = parser.parse_args(argv)
    print(table(count(args.root / "spectral_jax")))
    for folder in OUTSIDE:
        paths = sorted((args.root / folder).rglob("*.py"))
        lines = sum(code_lines(p.read_text(encoding="utf-8")) for p in paths)
        print(f"outside the package, in no total: {folder}/ {len(paths)} files, {lines} code lines")


if __name__ == "__main__":
    main()
