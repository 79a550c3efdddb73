"""Every docstring example in the package, and the README's Python examples, run as doctests.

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

import pytest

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


@pytest.mark.parametrize("name", MODULES)
def test_module_docstring_examples(name):
    module = importlib.import_module(name)
    tests = [t for t in doctest.DocTestFinder().find(module) if t.examples]
    results, report = _run(tests)
    assert results.attempted > 0, f"{name}: '>>>' in the source but no example found"
    assert results.failed == 0, report


def readme_python_blocks(text: str) -> list[tuple[int, str]]:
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


def test_readme_block_parser():
    text = "a\n```python\n>>> 1 + 1\n2\n```\n```sh\nmake\n```\n```pycon\n>>> x = 1\n```\n"
    assert readme_python_blocks(text) == [(3, ">>> 1 + 1\n2\n"), (10, ">>> x = 1\n")]


def test_readme_python_examples():
    blocks = readme_python_blocks(README.read_text(encoding="utf-8"))
    assert blocks, "README.md has no Python example"
    not_doctest = [start for start, block in blocks if not block.lstrip().startswith(">>>")]
    assert not not_doctest, f"README.md blocks at lines {not_doctest} are not in doctest form"
    # one doctest over the README with every line outside the blocks blanked: one namespace,
    # and the reported line numbers are the README's
    lines = [""] * (max(start + block.count("\n") for start, block in blocks) + 1)
    for start, block in blocks:
        lines[start - 1 : start - 1 + block.count("\n")] = block.splitlines()
    test = doctest.DocTestParser().get_doctest(
        "\n".join(lines), {"__name__": "README"}, "README.md", str(README), 0
    )
    results, report = _run([test])
    assert results.failed == 0, report
