"""Wavefront MTL material libraries, read by glshade (trimesh parses the OBJ geometry).

- ``mtllib``: the file name is the rest of the line (a name with spaces works); where no
  such file exists and the line holds several words, each word is a library (the OBJ
  specification allows a list).
- ``Kd`` (colour), ``Ks`` (specular colour) and ``Ns`` (Phong exponent; ``Ns 0`` is not
  an exponent glshade can use and is listed as ignored) are linear RGB / numbers.
- ``map_Kd [options] file``: the options the MTL specification defines are read, and the
  file name is the rest of the line after them (``map_Kd fuze uv.jpg``,
  ``map_Kd -s 1 1 1 tex.png``). ``-o u v`` (offset) and ``-s u v`` (scale) map the
  texture coordinates (``uv * s + o``, as Blender's importer does); ``-clamp on`` clamps
  to the edge, otherwise the texture repeats. Other options are listed as ignored
  (``-bm`` is a bump-map option: it does not apply to ``map_Kd``).
- Everything else a material sets is listed as ignored.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import glshade.meshes.texture as tex
from glshade.errors import MeshError
from glshade.files import read_regular_file
from glshade.meshes.policy import Loader, printable

#: MTL map options and how many numbers (or words) each takes: (least, most).
MAP_OPTIONS: dict[str, tuple[int, int]] = {
    "-blendu": (1, 1),
    "-blendv": (1, 1),
    "-bm": (1, 1),
    "-boost": (1, 1),
    "-cc": (1, 1),
    "-clamp": (1, 1),
    "-imfchan": (1, 1),
    "-mm": (2, 2),
    "-o": (1, 3),
    "-s": (1, 3),
    "-t": (1, 3),
    "-texres": (1, 1),
    "-type": (1, 1),
}

_TOKEN = re.compile(r"\S+")


def _number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def parse_map(rest: str) -> tuple[str, dict[str, list[str]]]:
    """The file name and the options of a map statement's text after its keyword.

    >>> parse_map("-s 1 1 1 -clamp on my tex.png")
    ('my tex.png', {'-s': ['1', '1', '1'], '-clamp': ['on']})
    """
    options: dict[str, list[str]] = {}
    tokens = list(_TOKEN.finditer(rest))
    k = 0
    while k < len(tokens) and tokens[k].group().lower() in MAP_OPTIONS:
        key = tokens[k].group().lower()
        least, most = MAP_OPTIONS[key]
        args: list[str] = []
        k += 1
        while k < len(tokens) and len(args) < most:
            word = tokens[k].group()
            if len(args) >= least and (not _number(word) or k == len(tokens) - 1):
                break  # an optional number, or the file name itself
            args.append(word)
            k += 1
        options[key] = args
    name = rest[tokens[k].start() :].strip() if k < len(tokens) else ""
    return name, options


@dataclass
class MtlMaterial:
    """One ``newmtl`` block, as glshade uses it."""

    name: str
    material: dict = field(default_factory=dict)  # scene-file keys: color, specular_color, ...
    texture: np.ndarray | None = None  # (h, w, 3) float32 linear
    sampler: tex.Sampler | None = None
    uv_scale: tuple[float, float] = (1.0, 1.0)
    uv_offset: tuple[float, float] = (0.0, 0.0)
    used: list = field(default_factory=list)
    ignored: list = field(default_factory=list)

    def map_uv(self, uv: np.ndarray) -> np.ndarray:
        """(n, 2) float64 the texture coordinates after ``-s`` and ``-o``."""
        return uv * np.asarray(self.uv_scale) + np.asarray(self.uv_offset)


def _floats(words: list[str], n: int) -> tuple[float, ...] | None:
    try:
        got = [float(w) for w in words[:n]]
    except ValueError:
        return None
    return tuple(got) if len(got) == n and all(np.isfinite(got)) else None


def _map_kd(m: MtlMaterial, rest: str, base: Path, loader: Loader) -> None:
    name, options = parse_map(rest)
    shown = printable(name)
    if not name:
        m.ignored.append("map_Kd (no file name)")
        return
    clamp = options.pop("-clamp", ["off"])[0].lower() == "on"
    wrap = "CLAMP_TO_EDGE" if clamp else "REPEAT"
    m.sampler = tex.Sampler(wrap, wrap)
    for key, attr, fill in (("-s", "uv_scale", 1.0), ("-o", "uv_offset", 0.0)):
        if key in options:
            words = options.pop(key) + [str(fill)] * 2
            got = _floats(words, 2)
            if got is None:
                m.ignored.append(f"map_Kd {key} {' '.join(words[:2])} (not numbers)")
            else:
                setattr(m, attr, got)
    for key, args in options.items():
        m.ignored.append(f"map_Kd option {key} {' '.join(args)}".rstrip())
    target, why = loader.resolve(name, base)
    if target is None:
        loader.drop(f"map_Kd {shown}", why, "the material's colour is used")
        return

    try:
        data = read_regular_file(target, "texture", MeshError)
        image = tex.decode_image(data, "")
    except MeshError as exc:
        reason = str(exc).removeprefix(f"{target}: ").removeprefix(": ")
        loader.drop(f"map_Kd {shown}", f"{reason} ({target})", "the material's colour is used")
        return
    m.texture = image[..., :3]
    m.used += ["map_Kd", f"sampler ({m.sampler.describe()})"]
    if m.uv_scale != (1.0, 1.0) or m.uv_offset != (0.0, 0.0):
        m.used.append(f"map_Kd -s {m.uv_scale} -o {m.uv_offset}")


def parse_mtl(text: str, base: Path, loader: Loader) -> dict[str, MtlMaterial]:
    """Material name -> :class:`MtlMaterial` of an MTL file's text; textures are looked for
    relative to ``base`` (the MTL's folder) under the loader's policy."""
    out: dict[str, MtlMaterial] = {}
    m: MtlMaterial | None = None
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        key, _, rest = line.partition(" ")
        if "\t" in key:
            key, _, more = key.partition("\t")
            rest = more + " " + rest
        rest = rest.strip()
        low = key.lower()
        if low == "newmtl":
            m = out[rest] = MtlMaterial(rest)
            continue
        if m is None:
            continue
        words = rest.split()
        if low in ("kd", "ks"):
            one = _floats(words, 1)
            got = _floats(words, 3) or (one * 3 if one else None)
            target = "color" if low == "kd" else "specular_color"
            if got is None or min(got) < 0.0:
                m.ignored.append(f"{key} {rest} (not three numbers >= 0)")
            else:
                m.material[target] = tuple(min(x, 1.0) for x in got)
                m.used.append(key.capitalize())
        elif low == "ns":
            got = _floats(words, 1)
            if got is None or not got[0] > 0.0:
                m.ignored.append(f"Ns {rest} (not an exponent > 0; the scene's shininess is used)")
            else:
                m.material["shininess"] = got[0]
                m.used.append("Ns")
        elif low == "map_kd":
            _map_kd(m, rest, base, loader)
        else:
            m.ignored.append(printable(key))
    return out
