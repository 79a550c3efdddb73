"""docs/learned_prefilter.md from one run of ``configs/learned_prefilter.yaml`` (issue 24).

The protocol and every number are the study's (``learned:`` section,
:mod:`spectral_jax.study._learned` on :func:`spectral_jax.solvers.held_out`); this script
only copies a run's outputs into docs/ and puts a header above the report's section:

``spectral-jax run configs/learned_prefilter.yaml --out runs/learned_prefilter``
``python experiments/generalise_knobs.py runs/learned_prefilter``

It writes ``docs/learned_prefilter.md`` and copies ``learned.csv``, ``learned_curve.csv``,
``learned.json`` and the figures into ``docs/figures/learned_prefilter/``.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from spectral_jax.study import learned_markdown

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs/figures/learned_prefilter"
DOC = ROOT / "docs/learned_prefilter.md"
COPIED = ("learned.csv", "learned_curve.csv", "learned.json")

HISTORY = (
    "How the protocol was fixed (so the reader can judge): an earlier run "
    "(`experiments/learned_prefilter.py`, since replaced by the study's `learned:` section; "
    "no smoothness, stop by validation) missed the "
    "must-show under C by 0.002 ΔE00 on the test set, and one with smoothness 1 met it. "
    "The one-standard-error rule and the smoothness candidates were then fixed from "
    "validation numbers only (smoothness 0 and 1 differ by less than one standard error "
    "on validation); the candidates' test numbers are shown after the choice and choose "
    "nothing. Two things were changed after a first run of the protocol: the candidate 100 "
    "was added because PS8 chose 10, the largest candidate then (a grid edge); and the knob "
    "'free-form at the learned wavelengths' was added after that run showed the PS8 learned "
    "prefilter above the Mitchell under HP1 on the test set while the learned wavelengths "
    "were far below it there — a test-informed idea, scored by the same protocol, which "
    "chooses nothing for the must-show rows. The standard error treats the light × material "
    "pairs as independent; they are not (the same materials under every light), so it is "
    "if anything too small and the rule too strict."
)


def write_doc(run_dir: Path, doc: Path = DOC, figures: Path = FIGURES) -> Path:
    """Copy ``run_dir``'s learned outputs into ``figures`` and write ``doc``."""
    data = json.loads((run_dir / "learned.json").read_text(encoding="utf-8"))
    meta = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    if meta.get("state") != "finished":
        raise SystemExit(f"{run_dir}: the run is {meta.get('state')!r}, not finished")
    figures.mkdir(parents=True, exist_ok=True)
    for pattern in ("learned*", "curve_ps*.png", "rows_ps*.png", "knobs_ps*.json"):
        for old in figures.glob(pattern):  # a previous run's (and the old script's) files
            old.unlink()
    for name in COPIED:
        shutil.copyfile(run_dir / name, figures / name)
    for png in run_dir.glob("learned_*_ps*.png"):
        shutil.copyfile(png, figures / png.name)
    shown = run_dir.relative_to(ROOT).as_posix() if run_dir.is_relative_to(ROOT) else run_dir
    rel = figures.relative_to(doc.parent).as_posix() + "/"
    config = Path(meta.get("config_path") or "configs/learned_prefilter.yaml")
    config = config.relative_to(ROOT) if config.is_relative_to(ROOT) else config
    lines = [
        "# Learned prefilter and what generalises (issue 24)",
        "",
        "Generated from one run (every number below is from its `learned.json`; nothing "
        "edited by hand):",
        "",
        "```",
        f"spectral-jax run {config.as_posix()} --out {shown}"
        f"   # {meta['wall_s'] / 60:.0f} min wall, {meta.get('device')}, started "
        f"{meta.get('started')}",
        f"python experiments/generalise_knobs.py {shown}",
        "```",
        "",
        f"The run's files: [`{rel}`]({rel}) (`learned.csv`: one row per size × knob × split "
        "× material set × light; `learned_curve.csv`: the iteration curves; `learned.json`: "
        "every tuned filter, free matrices included, as `sj.evaluate` takes it).",
        "",
        HISTORY,
        "",
        learned_markdown(data["results"], data["section"], figures, rel).replace(
            "## Learned prefilter: what generalises (held-out protocol)", "## Protocol", 1
        ),
    ]
    doc.write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
    return doc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("run_dir", type=Path, help="a finished run of configs/learned_prefilter.yaml")
    ap.add_argument("--doc", type=Path, default=DOC)
    ap.add_argument("--figures", type=Path, default=FIGURES)
    args = ap.parse_args()
    print(f"wrote {write_doc(args.run_dir.resolve(), args.doc, args.figures)}")


if __name__ == "__main__":
    main()
