"""``plan.json`` and ``report.md`` of a plan, written atomically (the study's writers)."""

from __future__ import annotations

import os
from pathlib import Path

from ..study import atomic_write_json, atomic_write_text


def _f(x) -> str:
    return "–" if x is None else f"{x:.3f}"


def plan_report(p: dict) -> str:
    """The plan as markdown: the answer, what it stores, the candidates, what was unused."""
    b = p["budget"]
    lines = [f"# Plan for {p['scene']}", "", f"Budget: {b['statistic']} ΔE00 ≤ {b['value']:g}."]
    if p["method"] is None:
        lines += ["", "**No candidate meets the budget.**"]
    else:
        pr, st = p["predicted"], p["storage"]
        lines += [
            "",
            f"**{p['label']}** (lights {p['lights']}"
            + (f", product {p['product']}" if p["product"] else "")
            + f"): predicted mean {pr['mean']:.3f}, q97.5 {pr['q97_5']:.3f}, max "
            f"{pr['max']:.3f} over {len(pr['pairs'])} (light, material) pairs.",
        ]
        if p["filter"] and p["filter"]["kind"] == "free":
            w = p["filter"]["weights"]
            lines.append(
                f"Filter: a learned prefilter (kind free), a {len(w)} × {len(w[0])} matrix "
                "(`filter.weights` in plan.json) taking each 5 nm spectrum to its stored "
                "samples: the import step, applied when the scene is written, not stored "
                "with it."
            )
        elif p["filter"]:
            f = p["filter"]
            nums = ", ".join(
                f"{k} {v:.4g}" if isinstance(v, float | int) else f"{k} {v}"
                for k, v in f.items()
                if k != "kind"
            )
            lines.append(f"Filter: {f['kind']} ({nums}).")
        if p.get("warp"):
            lines.append(
                "Warp (MESE's learned phases at 380, 430, …, 780 nm; the decoder needs them): "
                + ", ".join(f"{x:.4f}" for x in p["warp"])
            )
        if p["wavelengths"]:
            lines.append("Wavelengths (nm): " + ", ".join(f"{w:.2f}" for w in p["wavelengths"]))
        if p["product"] is None:
            lines.append(
                "Prediction semantics: the method's own (the 5 nm sum of its reconstruction); "
                "a renderer given the reconstruction integrates its linear interpolant, so "
                "`--render` may differ from the prediction by more than for PS."
            )
        if p["stored_form"] != "samples":
            lines.append(
                f"Stored form: {p['stored_form']} — a renderer needs {p['method']}'s decoder "
                "for these; plan.json's `reconstructed` is the 5 nm table otherwise (81 "
                "values per spectrum)."
            )
        if p["in_sample"]:
            lines.append(
                "The score is in-sample: the filter (or basis) was fitted to these very "
                "spectra; a new material in the scene may score worse."
            )
        lines.append(
            f"Stored values over the scene: {st['chosen']:.0f}"
            + (
                f"; the cheapest plain representation within the budget, "
                f"{st['cheapest_plain']}, stores {st['cheapest_plain_stored']:.0f} "
                f"(saved {st['saved']:.0f})."
                if st["cheapest_plain"]
                else "; no plain representation meets the budget."
            )
        )
        cp = st["chosen_parts"]
        basis = f", plus a {cp['basis']:.0f}-value basis" if cp["basis"] else ""
        lines.append(
            f"Per spectrum: {cp['per_light']:.1f} values per light, "
            f"{cp['per_material']:.1f} per material{basis}."
        )
        if p["negative_samples"]:
            lines += ["", "Negative stored samples (many renderers refuse negative emission):"]
            lines += [
                f"- {n['role']} {n['name']}: min {n['min']:.4f}" for n in p["negative_samples"]
            ]
        c = p.get("constrained")
        if c and c["offered"]:
            cp_, cc = c["predicted"], c["cost"]
            lines += [
                "",
                f"Constrained variant ({c['rule']}; `constrained.stored` in plan.json): "
                f"predicted mean {cp_['mean']:.3f}, q97.5 {cp_['q97_5']:.3f}, max "
                f"{cp_['max']:.3f} — a cost of {cc['mean']:+.3f} mean, {cc['q97_5']:+.3f} "
                f"q97.5, {cc['max']:+.3f} max ΔE00.",
            ]
        elif c:
            lines += ["", f"No constrained variant: {c['reason']}."]
        h = p.get("holdout")
        if h and h["offered"]:
            ho, hi = h["held_out"], h["in_sample_same_materials"]
            lines += [
                "",
                f"Held out ({h['split']}; {len(h['fitted_on'])} fitted, {len(h['scored_on'])} "
                f"scored): mean {ho['mean']:.3f}, q97.5 {ho['q97_5']:.3f}, max {ho['max']:.3f} "
                f"on materials it was not fitted to, against {hi['mean']:.3f} / "
                f"{hi['q97_5']:.3f} / {hi['max']:.3f} in-sample on the same ones: what a new "
                "material in the scene may expect ("
                + ("within" if h["meets_budget_held_out"] else "outside")
                + " the budget).",
            ]
        elif h:
            lines += ["", f"No holdout: {h['reason']}."]
        rendered = {}
        if "render" in p:
            r = p["render"]
            rendered = {(a, m): d for a, m, d, _ in r["pairs"]}
            lines += [
                "",
                f"Rendered in Mitsuba 3 ({r['spp']} spp × {len(r['seeds'])} seeds, flat-lit "
                f"patches): mean {r['rendered']['mean']:.3f}, q97.5 {r['rendered']['q97_5']:.3f}, "
                f"max {r['rendered']['max']:.3f}; |rendered − predicted| mean "
                f"{r['gap']['mean_abs']:.4f}, max {r['gap']['max_abs']:.4f}.",
            ]
        head = "| light | material | ΔE00 |" + (" rendered |" if rendered else "")
        lines += ["", head, "|---|---|---|" + ("---|" if rendered else "")]
        lines += [
            f"| {a} | {m} | {d:.3f} |" + (f" {rendered[(a, m)]:.3f} |" if rendered else "")
            for a, m, d in pr["pairs"]
        ]
    lines += [
        "",
        "## Candidates",
        "",
        "| candidate | lights | stored (scene) | mean | q97_5 | max | in-sample |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in p["candidates"]:
        lines.append(
            f"| {c['label']} | {c['lights']} | {c['stored_total']:.0f} | {_f(c['mean'])} | "
            f"{_f(c['q97_5'])} | {_f(c['max'])} | {'yes' if c['in_sample'] else 'no'} |"
        )
    for s in p["skipped"]:
        lines.append(f"- skipped {s['candidate']}: {s['reason']}")
    ne = p.get("not_evaluated")
    if ne:
        lines.append(f"- not evaluated ({ne['reason']}): {', '.join(ne['candidates'])}")
    lines += ["", "## Unused", ""]
    lines += [f"- {u['element']}: {u['reason']}" for u in p["unused"]] or ["(none)"]
    return "\n".join(lines) + "\n"


def write_plan(p: dict, out: str | os.PathLike) -> tuple[Path, Path]:
    """Write ``out/plan.json`` and ``out/report.md`` (each atomically)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a directory")
    atomic_write_json(out / "plan.json", p)
    atomic_write_text(out / "report.md", plan_report(p))
    return out / "plan.json", out / "report.md"
