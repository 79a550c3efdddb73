"""Read a Mitsuba 3 XML scene's spectra (no Mitsuba needed): what a plan can model.

Read: emitters' spectra (``<spectrum value="λ:v, …">``, ``<spectrum filename="….spd">``,
``<spectrum type="d65">``, ``<spectrum type="blackbody">``, a constant
``<spectrum value="v">``/``<float>``), diffuse BSDFs' ``reflectance`` (also inside
``twosided``; a ``<spectrum>``, ``<float>`` or ``<rgb>``, the last as the Jakob–Hanika
sigmoid Mitsuba 3 renders for it), ``<default>``/``$name`` substitution and ``<include>``.
Irregular spectra go onto the 380–780 nm, 5 nm grid by linear interpolation, zero outside
their range (Mitsuba's irregular spectrum). What cannot be modelled (bitmap textures,
non-diffuse BSDFs' parameters, RGB emitters) is listed in :attr:`Scene.unused` with the
reason.

Safety: the XML is parsed by expat with document type declarations refused (so no entity
can expand), the file, a value string and a spectrum's entry count are capped before
anything is parsed or allocated, and includes are followed with a loop check. Every bad
scene raises ``ValueError`` with one line naming the file and the element.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path
from xml.parsers import expat

import numpy as np

from ..datasets import illuminant, wavelengths

#: Largest scene or .spd file read (bytes).
MAX_FILE_BYTES = 8 * 1024 * 1024
#: Longest attribute value of a spectrum (characters) and most (λ, v) entries.
MAX_VALUE_CHARS = 200_000
MAX_ENTRIES = 10_000
#: Wavelength range a scene spectrum may span (nm).
MIN_NM, MAX_NM = 360.0, 830.0
#: Deepest include nesting.
MAX_INCLUDE_DEPTH = 16
#: Emitter parameters that carry the emitted spectrum.
EMITTER_PARAMS = ("radiance", "irradiance", "intensity")
#: BSDF types whose ``reflectance`` a plan models; nesting types it looks through.
DIFFUSE = ("diffuse",)
NESTING = ("twosided", "mask", "blendbsdf")


@dataclasses.dataclass(frozen=True)
class SceneSpectrum:
    """One spectrum of the scene: ``name`` (its element's id, else the nearest ancestor's),
    ``role`` (``light``/``material``), ``element`` (file:line and tag path), ``values`` (81,)
    on the 5 nm grid, ``source`` (``spectrum``, ``spd``, ``d65``, ``blackbody``, ``float``,
    ``rgb``) and, for ``rgb``, the colour and the sigmoid coefficients."""

    name: str
    role: str
    element: str
    values: np.ndarray
    source: str
    rgb: tuple[float, float, float] | None = None
    coefficients: tuple[float, float, float] | None = None
    #: (file, line, column) of the element (what ``write_scene`` replaces); None: not in a file
    key: tuple[str, int, int] | None = None


@dataclasses.dataclass(frozen=True)
class Scene:
    """A read scene: its lights and materials (:class:`SceneSpectrum`) and ``unused``
    ([{``element``, ``reason``}])."""

    path: str
    lights: tuple[SceneSpectrum, ...]
    materials: tuple[SceneSpectrum, ...]
    unused: tuple[dict, ...]
    #: file → its element tree, and include element key → the file it names (write_scene)
    trees: dict = dataclasses.field(default_factory=dict, repr=False, compare=False)
    includes: dict = dataclasses.field(default_factory=dict, repr=False, compare=False)

    def light_array(self) -> np.ndarray:
        return np.stack([s.values for s in self.lights])

    def material_array(self) -> np.ndarray:
        return np.stack([s.values for s in self.materials])


@dataclasses.dataclass
class _Node:
    tag: str
    attrib: dict
    line: int
    file: str
    children: list = dataclasses.field(default_factory=list)
    parent: _Node | None = None
    col: int = 0

    @property
    def key(self) -> tuple[str, int, int]:
        return (self.file, self.line, self.col)

    def where(self) -> str:
        return f"{self.file}:{self.line}: <{self.tag}{_ident(self)}>"


def _ident(node: _Node) -> str:
    bits = [f' {k}="{node.attrib[k]}"' for k in ("type", "id", "name") if k in node.attrib]
    return "".join(bits)


def _read_bytes(path: Path, what: str, at: str) -> bytes:
    try:
        size = os.stat(path).st_size
        if size > MAX_FILE_BYTES:
            raise ValueError(f"{at}: {what} {path} is {size} bytes (limit {MAX_FILE_BYTES})")
        with open(path, "rb") as f:
            return f.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ValueError(f"{at}: cannot read {what} {path}: {e.strerror or e}") from None


def _parse_xml(path: Path, at: str) -> _Node:
    """The element tree of ``path`` (expat; DOCTYPE and entity declarations refused)."""
    raw = _read_bytes(path, "scene file", at)
    name = str(path)
    p = expat.ParserCreate()
    root: list[_Node] = []
    stack: list[_Node] = []

    def refuse(*_):
        raise ValueError(f"{name}:{p.CurrentLineNumber}: document type declarations are refused")

    def start(tag, attrib):
        node = _Node(tag, dict(attrib), p.CurrentLineNumber, name, col=p.CurrentColumnNumber)
        if stack:
            node.parent = stack[-1]
            stack[-1].children.append(node)
        else:
            root.append(node)
        stack.append(node)

    def end(tag):
        stack.pop()

    p.StartDoctypeDeclHandler = refuse
    p.EntityDeclHandler = refuse
    p.StartElementHandler = start
    p.EndElementHandler = end
    try:
        p.Parse(raw, True)
    except expat.ExpatError as e:
        msg = expat.errors.messages[e.code]
        raise ValueError(f"{name}:{e.lineno}: malformed XML ({msg})") from None
    if not root:
        raise ValueError(f"{name}: no root element")
    return root[0]


_VAR = re.compile(r"\$([A-Za-z_][A-Za-z0-9_]*)")


class _Reader:
    def __init__(self):
        self.defaults: dict[str, str] = {}
        self.lights: list[SceneSpectrum] = []
        self.materials: list[SceneSpectrum] = []
        self.unused: list[dict] = []
        self.rgb: list[tuple[SceneSpectrum, tuple]] = []
        self.trees: dict[str, _Node] = {}
        self.includes: dict[tuple, str] = {}
        self.grid = wavelengths()

    # -- structure ----------------------------------------------------------------------
    def read_file(self, path: Path, chain: tuple[Path, ...], at: str) -> None:
        path = path.resolve()
        if path in chain:
            raise ValueError(f"{at}: include loop: {path} includes itself (via {chain[-1]})")
        if len(chain) >= MAX_INCLUDE_DEPTH:
            raise ValueError(f"{at}: includes nested deeper than {MAX_INCLUDE_DEPTH}")
        root = _parse_xml(path, at)
        self.trees.setdefault(str(path), root)
        self.walk(root, (*chain, path))

    def sub(self, node: _Node, key: str) -> str | None:
        v = node.attrib.get(key)
        if v is None:
            return None

        def rep(m):
            if m.group(1) not in self.defaults:
                raise ValueError(f"{node.where()}: ${m.group(1)} has no <default>")
            return self.defaults[m.group(1)]

        return _VAR.sub(rep, v)

    def walk(self, node: _Node, chain: tuple[Path, ...]) -> None:
        for child in node.children:
            if child.tag == "default":
                name, value = child.attrib.get("name"), child.attrib.get("value")
                if not name or value is None:
                    raise ValueError(f"{child.where()}: <default> needs name and value")
                self.defaults.setdefault(name, value)  # a command-line -D wins: first set
            elif child.tag == "include":
                fn = self.sub(child, "filename")
                if not fn:
                    raise ValueError(f"{child.where()}: <include> needs a filename")
                target = Path(child.file).parent / fn
                self.includes[child.key] = str(target.resolve())
                self.read_file(target, chain, child.where())
            elif child.tag == "emitter":
                self.emitter(child)
            elif child.tag == "bsdf":
                self.bsdf(child, child)
            elif child.tag in ("shape", "scene"):
                self.walk(child, chain)
            elif child.tag in ("texture",):
                self.unused.append({"element": child.where(), "reason": "texture outside a BSDF"})

    def name_of(self, node: _Node) -> str:
        n: _Node | None = node
        while n is not None:
            if "id" in n.attrib:
                return self.sub(n, "id") or n.attrib["id"]
            n = n.parent
        return f"{Path(node.file).name}:{node.line}"

    # -- emitters and BSDFs -------------------------------------------------------------
    def emitter(self, node: _Node) -> None:
        kind = self.sub(node, "type") or ""
        found = False
        for child in node.children:
            param = self.sub(child, "name")
            if param not in EMITTER_PARAMS:
                continue
            found = True
            if child.tag == "rgb":
                self.unused.append(
                    {
                        "element": child.where(),
                        "reason": "an RGB emitter (Mitsuba scales a sigmoid by D65): give a "
                        "<spectrum> to plan it",
                    }
                )
                continue
            if child.tag == "texture":
                self.unused.append({"element": child.where(), "reason": "textured emission"})
                continue
            values, source = self.spectrum(child)
            if np.any(values < 0):
                raise ValueError(f"{child.where()}: negative emission")
            if not np.any(values > 0):
                raise ValueError(f"{child.where()}: emission is zero on 380–780 nm")
            self.lights.append(
                SceneSpectrum(
                    self.name_of(child), "light", child.where(), values, source, key=child.key
                )
            )
        if not found:
            if kind == "d65":
                v = np.asarray(illuminant("D65"), dtype=np.float64)
                self.lights.append(
                    SceneSpectrum(self.name_of(node), "light", node.where(), v, "d65")
                )
            else:
                self.unused.append(
                    {"element": node.where(), "reason": f"emitter {kind!r} gives no spectrum"}
                )

    def bsdf(self, node: _Node, outer: _Node) -> None:
        kind = self.sub(node, "type") or ""
        if kind in NESTING:
            inner = [c for c in node.children if c.tag == "bsdf"]
            for c in inner:
                self.bsdf(c, outer)
            if kind != "twosided":
                self.unused.append(
                    {
                        "element": node.where(),
                        "reason": f"{kind!r}: its own parameters (weights, opacity) are not "
                        "modelled; the nested BSDFs are",
                    }
                )
            return
        if kind not in DIFFUSE:
            self.unused.append(
                {
                    "element": node.where(),
                    "reason": f"non-diffuse BSDF {kind!r}: its parameters are not modelled",
                }
            )
            return
        for child in node.children:
            if self.sub(child, "name") != "reflectance":
                continue
            if child.tag == "texture":
                ttype = self.sub(child, "type") or ""
                self.unused.append(
                    {
                        "element": child.where(),
                        "reason": f"{ttype or 'a'} texture: no single spectrum to model",
                    }
                )
                continue
            if child.tag == "ref":
                self.unused.append({"element": child.where(), "reason": "a referenced texture"})
                continue
            name = self.name_of(child) if "id" in child.attrib else self.name_of(outer)
            if child.tag == "rgb":
                rgb = self.rgb_value(child)
                spec = SceneSpectrum(name, "material", child.where(), None, "rgb", key=child.key)
                self.rgb.append((spec, rgb))
                continue
            values, source = self.spectrum(child)
            self.materials.append(
                SceneSpectrum(name, "material", child.where(), values, source, key=child.key)
            )

    # -- values -------------------------------------------------------------------------
    def rgb_value(self, node: _Node) -> tuple[float, float, float]:
        text = self.sub(node, "value") or ""
        if len(text) > 200:
            raise ValueError(f"{node.where()}: rgb value too long")
        parts = [p for p in re.split(r"[,\s]+", text.strip()) if p]
        try:
            v = [float(p) for p in parts]
        except ValueError:
            raise ValueError(f"{node.where()}: rgb value {text!r} is not numbers") from None
        if len(v) == 1:
            v = v * 3
        if len(v) != 3 or not all(np.isfinite(v)) or min(v) < 0 or max(v) > 1:
            raise ValueError(f"{node.where()}: rgb reflectance must be 3 numbers in [0, 1]")
        return (v[0], v[1], v[2])

    def spectrum(self, node: _Node) -> tuple[np.ndarray, str]:
        where = node.where()
        if node.tag == "float":
            return self.constant(node, self.sub(node, "value")), "float"
        if node.tag != "spectrum":
            raise ValueError(f"{where}: expected <spectrum> or <float>")
        kind = self.sub(node, "type")
        if kind == "d65":
            return np.asarray(illuminant("D65"), dtype=np.float64) * self.scale(node), "d65"
        if kind == "blackbody":
            return self.blackbody(node), "blackbody"
        if kind is not None and kind not in ("irregular", "regular"):
            raise ValueError(f"{where}: unknown spectrum type {kind!r}")
        fn = self.sub(node, "filename")
        if fn is not None:
            path = Path(node.file).parent / fn
            raw = _read_bytes(path, ".spd file", where)
            text = raw.decode("utf-8", errors="replace")
            lines = [ln.split("#", 1)[0].strip() for ln in text.splitlines()]
            pairs = [ln for ln in lines if ln]
            if len(pairs) > MAX_ENTRIES:
                raise ValueError(f"{where}: {path} has more than {MAX_ENTRIES} entries")
            rows = []
            for i, ln in enumerate(pairs):
                cells = ln.replace(",", " ").split()
                try:
                    rows.append((float(cells[0]), float(cells[1])))
                except (ValueError, IndexError):
                    raise ValueError(f"{where}: {path}: bad line {i + 1} {ln[:40]!r}") from None
            return self.tabulated(np.asarray(rows, dtype=np.float64).reshape(-1, 2), where), "spd"
        text = self.sub(node, "value")
        if text is None:
            raise ValueError(f"{where}: <spectrum> needs value, filename or a type")
        if len(text) > MAX_VALUE_CHARS:
            raise ValueError(f"{where}: value has {len(text)} characters (limit {MAX_VALUE_CHARS})")
        if ":" not in text:
            return self.constant(node, text), "float"
        if text.count(",") >= MAX_ENTRIES:
            raise ValueError(f"{where}: more than {MAX_ENTRIES} entries")
        rows = []
        for item in (t.strip() for t in text.split(",")):
            if not item:
                continue
            a, sep, b = item.partition(":")
            try:
                rows.append((float(a), float(b)))
            except ValueError:
                raise ValueError(f"{where}: entry {item[:40]!r} is not λ:value") from None
        return self.tabulated(np.asarray(rows, dtype=np.float64).reshape(-1, 2), where), "spectrum"

    def scale(self, node: _Node) -> float:
        for c in node.children:
            if c.tag == "float" and self.sub(c, "name") == "scale":
                return float(self.constant(c, self.sub(c, "value"))[0])
        return 1.0

    def constant(self, node: _Node, text: str | None) -> np.ndarray:
        try:
            v = float(text or "")
        except ValueError:
            raise ValueError(f"{node.where()}: value {text!r} is not a number") from None
        if not np.isfinite(v):
            raise ValueError(f"{node.where()}: value {text!r} is not finite")
        return np.full(self.grid.size, v)

    def blackbody(self, node: _Node) -> np.ndarray:
        import colour

        t = None
        for c in node.children:
            if c.tag == "float" and self.sub(c, "name") == "temperature":
                t = float(self.constant(c, self.sub(c, "value"))[0])
        if t is None or not t > 0:
            raise ValueError(f"{node.where()}: blackbody needs a positive temperature")
        shape = colour.SpectralShape(float(self.grid[0]), float(self.grid[-1]), 5.0)
        v = np.asarray(colour.sd_blackbody(t, shape).values, dtype=np.float64)
        return v / v.max() * self.scale(node)

    def tabulated(self, rows: np.ndarray, where: str) -> np.ndarray:
        if rows.shape[0] < 2:
            raise ValueError(f"{where}: a tabulated spectrum needs at least 2 entries")
        wl, v = rows[:, 0], rows[:, 1]
        if not (np.all(np.isfinite(wl)) and np.all(np.isfinite(v))):
            raise ValueError(f"{where}: non-finite wavelength or value")
        if wl.min() < MIN_NM or wl.max() > MAX_NM:
            raise ValueError(
                f"{where}: wavelengths {wl.min():g}–{wl.max():g} nm outside "
                f"{MIN_NM:g}–{MAX_NM:g} nm"
            )
        if np.any(np.diff(wl) <= 0):
            raise ValueError(f"{where}: wavelengths must be strictly increasing")
        return np.interp(self.grid, wl, v, left=0.0, right=0.0)


def _rgb_lab(rgb: np.ndarray) -> np.ndarray:
    """CIELAB (D65) of linear sRGB values (K, 3), via colour-science."""
    import colour

    white = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    xyz = colour.RGB_to_XYZ(rgb, colour.RGB_COLOURSPACES["sRGB"], apply_cctf_decoding=False)
    return colour.XYZ_to_Lab(xyz, white)


def read_scene(path: str | os.PathLike) -> Scene:
    """Read a Mitsuba 3 XML scene (see the module docstring); ValueError names the file and
    element of anything wrong. Needs at least one light and one material."""
    reader = _Reader()
    path = Path(path)
    reader.read_file(path, (), str(path))
    materials = list(reader.materials)
    if reader.rgb:
        from ..representations import fit_sigmoid_lab, sigmoid_spectrum

        rgb = np.asarray([r for _, r in reader.rgb], dtype=np.float64)
        coeffs, _ = fit_sigmoid_lab(_rgb_lab(rgb))
        values = np.asarray(sigmoid_spectrum(coeffs), dtype=np.float64)
        coeffs = np.asarray(coeffs, dtype=np.float64)
        for (s, r), v, c in zip(reader.rgb, values, coeffs, strict=True):
            materials.append(dataclasses.replace(s, values=v, rgb=r, coefficients=tuple(c)))
    if not reader.lights:
        raise ValueError(f"{path}: no emitter with a spectrum the plan can use")
    if not materials:
        raise ValueError(f"{path}: no diffuse BSDF with a reflectance the plan can use")
    _check_unique(reader.lights, path)
    _check_unique(materials, path)
    return Scene(
        str(path),
        tuple(reader.lights),
        tuple(materials),
        tuple(reader.unused),
        trees=reader.trees,
        includes=reader.includes,
    )


def _check_unique(items, path) -> None:
    seen: dict[str, str] = {}
    for s in items:
        if s.name in seen:
            raise ValueError(
                f"{s.element}: name {s.name!r} also used at {seen[s.name]} (give each an id)"
            )
        seen[s.name] = s.element
