"""Run the package's docstring examples and the README's Python examples as doctests.

The tests live at the end of ``tests/test_evaluate.py``, after the evaluation tests, so
that under ``pytest-xdist --dist loadfile`` they run in the same process and reuse the
programs those tests compiled (the SPEC §5 Mitchell figure, the colour-science inputs).

The README's ```pycon / ```python blocks are run verbatim, in order, in one namespace (a
later block may use names an earlier one defined); every such block must be in doctest form
(``>>>`` prompts with their real output), so none is skipped silently. Outputs are written
to be dtype-robust (rounded floats, shapes), so they hold in float64 (the tests) and in
float32 (JAX's default, what a user gets).
"""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "spectral_jax"
README = ROOT / "README.md"
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE

#: modules whose source holds a docstring example (a text scan: nothing is imported to
#: collect them)
MODULES = sorted(
    ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
    for p in PACKAGE.rglob("*.py")
    if ">>>" in p.read_text(encoding="utf-8")
)

_FENCE = re.compile(r"^```(\w*)\s*$")


def _run(tests: list[doctest.DocTest]) -> tuple[doctest.TestResults, str]:
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    out: list[str] = []
    for test in tests:
        runner.run(test, out=out.append)
    return runner.summarize(verbose=False), "".join(out)


def module_examples(name: str) -> tuple[doctest.TestResults, str]:
    """(results, failure report) of every docstring example of module ``name``."""
    module = importlib.import_module(name)
    return _run([t for t in doctest.DocTestFinder().find(module) if t.examples])


def python_blocks(text: str) -> list[tuple[int, str]]:
    """(first line number, text) of every ```python / ```pycon block of a Markdown text."""
    blocks, lang, start, lines = [], None, 0, []
    for number, line in enumerate(text.splitlines(), start=1):
        fence = _FENCE.match(line)
        if fence and lang is None:
            lang, start, lines = fence.group(1), number + 1, []
        elif fence:
            if lang in ("python", "pycon"):
                blocks.append((start, "\n".join(lines) + "\n"))
            lang = None
        elif lang is not None:
            lines.append(line)
    return blocks


def readme_examples(path: Path = README) -> tuple[doctest.TestResults, str, list[int]]:
    """(results, failure report, first lines of blocks not in doctest form) of a README."""
    blocks = python_blocks(path.read_text(encoding="utf-8"))
    not_doctest = [start for start, block in blocks if not block.lstrip().startswith(">>>")]
    # one doctest over the file with every line outside the blocks blanked: one namespace,
    # and the reported line numbers are the file's
    lines = [""] * (max((start + block.count("\n") for start, block in blocks), default=0) + 1)
    for start, block in blocks:
        lines[start - 1 : start - 1 + block.count("\n")] = block.splitlines()
    test = doctest.DocTestParser().get_doctest(
        "\n".join(lines), {"__name__": "README"}, path.name, str(path), 0
    )
    results, report = _run([test])
    return results, report, not_doctest
