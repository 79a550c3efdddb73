"""``--write-scene OUT.xml``: the scene with every planned spectrum replaced by what the
plan's representation stores.

PS: the N (λ, value) pairs Mitsuba's irregular spectrum interpolates (lights kept dense: the
81 values on the 5 nm grid); other methods: the reconstruction on the 5 nm grid. Every other
element and attribute is written as read (``$name`` references and ``<default>`` included);
XML comments are not kept. Each included file that holds a replaced spectrum or includes
one is written beside OUT as ``OUT-stem.included-stem.xml`` and its ``<include>`` rewritten;
where OUT's folder is not the scene's, relative ``filename`` paths of what is kept are made
absolute so they still resolve. Written atomically.
"""

from __future__ import annotations

import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..study import atomic_write_text
from ._scene import Scene


def _pairs(wl, values) -> str:
    return ", ".join(f"{float(w)!r}:{float(v)!r}" for w, v in zip(wl, values, strict=True))


def planned_pairs(plan: dict, role: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    """``(wavelengths, values)`` a renderer is given for ``name`` (``role`` ``lights`` or
    ``materials``): PS samples at the plan's wavelengths (lights kept dense: the 81 dense
    values), else the reconstruction on the 5 nm grid."""
    rec = plan["stored"][role][name]
    if plan["method"] == "PS" and not (role == "lights" and plan["lights"] == "dense"):
        return np.asarray(plan["wavelengths"]), np.asarray(rec["stored"])
    return np.asarray(plan["grid_nm"]), np.asarray(rec["reconstructed"])


def constrained_plan(plan: dict) -> dict:
    """``plan`` with its stored values replaced by its constrained variant's (emission ≥ 0,
    reflectances in [0, 1]) and its predictions by the variant's, for :func:`write_scene`.
    The plan itself where it needs no variant; ValueError where none can be offered."""
    c = plan.get("constrained")
    if c is None:
        return plan
    if not c["offered"]:
        raise ValueError(f"no constrained variant: {c['reason']}")
    stored = {}
    for role in ("lights", "materials"):
        values = c["stored"][role]
        stored[role] = (
            plan["stored"][role]
            if values is None
            else {name: {"stored": v} for name, v in values.items()}
        )
    return {**plan, "stored": stored, "predicted": c["predicted"], "negative_samples": []}


def replacements(scene: Scene, plan: dict, allow_negative: bool = False) -> dict:
    """Element key → the ``(tag, attributes)`` that replace it (children dropped).
    ValueError if the plan stores negative emission, unless ``allow_negative``."""
    if plan.get("method") is None:
        raise ValueError("the plan has no representation (no candidate met the budget)")
    neg = [n for n in plan.get("negative_samples") or [] if n["role"] == "light"]
    if neg and not allow_negative:
        raise ValueError(
            f"the plan stores negative emission for light {neg[0]['name']!r} (min "
            f"{neg[0]['min']:.4g}{f', and {len(neg) - 1} more' if len(neg) > 1 else ''}); many "
            "renderers refuse it (allow_negative / --allow-negative writes it anyway)"
        )
    out = {}
    for role, items in (("lights", scene.lights), ("materials", scene.materials)):
        for s in items:
            if s.key is None:
                continue
            text = _pairs(*planned_pairs(plan, role, s.name))
            param = "reflectance" if role == "materials" else _param_name(scene, s)
            out[s.key] = ("spectrum", {"name": param, "value": text})
    return out


def _param_name(scene: Scene, s) -> str:
    node = _find(scene, s.key)
    return node.attrib.get("name", "radiance") if node is not None else "radiance"


def _find(scene: Scene, key):
    stack = list(scene.trees.values())
    while stack:
        n = stack.pop()
        if n.key == key:
            return n
        stack.extend(n.children)
    return None


def _touched(scene: Scene, keys: set) -> set[str]:
    """Files to write: those holding a replaced element, and every file including one."""
    direct = {k[0] for k in keys}
    parents: dict[str, set[str]] = {}
    for inc_key, target in scene.includes.items():
        parents.setdefault(target, set()).add(inc_key[0])
    out, todo = set(direct), list(direct)
    while todo:
        for p in parents.get(todo.pop(), ()):
            if p not in out:
                out.add(p)
                todo.append(p)
    return out


def write_scene(
    scene: Scene, plan: dict, out: str | os.PathLike, allow_negative: bool = False
) -> list[Path]:
    """Write the replaced scene to ``out`` (see the module docstring); the paths written.
    A plan with negative stored emission raises ValueError unless ``allow_negative``."""
    out = Path(out)
    if out.suffix.lower() != ".xml":
        raise ValueError(f"--write-scene {out}: expected a .xml path")
    repl = replacements(scene, plan, allow_negative)
    main = str(Path(scene.path).resolve())
    files = _touched(scene, set(repl)) | {main}
    names = {main: out}
    for f in sorted(files - {main}):
        names[f] = out.with_name(f"{out.stem}.{Path(f).stem}.xml")
    absolute = out.resolve().parent != Path(main).parent
    written = []
    for f in sorted(files, key=lambda f: f != main):
        text = _serialise(scene.trees[f], repl, scene.includes, names, absolute, 0)
        atomic_write_text(names[f], '<?xml version="1.0" encoding="utf-8"?>\n' + text)
        written.append(names[f])
    return written


def _serialise(node, repl, includes, names, absolute, depth) -> str:
    pad = "    " * depth
    if node.key in repl:
        tag, attrib = repl[node.key]
        children = []
    else:
        tag, attrib, children = node.tag, dict(node.attrib), node.children
        if tag == "include" and node.key in includes and includes[node.key] in names:
            attrib["filename"] = names[includes[node.key]].name
        elif absolute:
            _absolute_paths(node, attrib)
    head = pad + "<" + tag + "".join(f" {k}={quoteattr(v)}" for k, v in attrib.items())
    if not children:
        return head + "/>\n"
    body = "".join(_serialise(c, repl, includes, names, absolute, depth + 1) for c in children)
    return f"{head}>\n{body}{pad}</{tag}>\n"


def _absolute_paths(node, attrib) -> None:
    base = Path(node.file).parent
    for key in ("filename",):
        v = attrib.get(key)
        if v and "$" not in v and not Path(v).is_absolute():
            attrib[key] = str(base / v)
    if node.tag == "string" and attrib.get("name") == "filename":
        v = attrib.get("value", "")
        if v and "$" not in v and not Path(v).is_absolute():
            attrib["value"] = str(base / v)
