"""Base-colour textures as files define them: the sampler (wrap and filter modes), image
decoding to linear values, ``KHR_texture_transform``, and the numpy sampler the oracle uses.

The GPU side (``glshade/gpu/textures.py``, ``shaders/material.glsl``) samples what
:func:`sample` computes:

- **Wrap modes** per axis, glTF's names: ``REPEAT`` (glTF's default, and MTL's unless
  ``-clamp on``), ``MIRRORED_REPEAT``, ``CLAMP_TO_EDGE``. The texel index ``i`` of a
  coordinate is wrapped as OpenGL 3.3 §3.8.10 does: repeat ``i mod w``; mirrored repeat
  ``i mod 2w`` folded back (``2w - 1 - i`` on the second half); clamp ``0..w-1``.
- **Filters**: ``NEAREST`` or ``LINEAR`` magnification; minification may ask for mipmaps
  (``LINEAR_MIPMAP_LINEAR`` ...), which the GPU builds. :func:`sample` is the
  magnified case (the base level); :func:`sample_lod` takes the texture coordinates'
  window derivatives and minifies as OpenGL 3.3 §3.8.11 does (:func:`mip_levels`,
  :func:`level_of_detail`: the specification's exact log2, or llvmpipe's approximation).
- Texel centres at ``(i + 0.5) / w``; ``v`` points up (``(0, 0)`` is the image's
  bottom-left; glTF's ``v`` is flipped on reading).
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np

from glshade.errors import MeshError

WRAP_MODES: tuple[str, ...] = ("REPEAT", "MIRRORED_REPEAT", "CLAMP_TO_EDGE")
"""The wrap modes a sampler may have (glTF 2.0 ``sampler.wrapS/wrapT``)."""

FILTERS: tuple[str, ...] = (
    "NEAREST",
    "LINEAR",
    "NEAREST_MIPMAP_NEAREST",
    "LINEAR_MIPMAP_NEAREST",
    "NEAREST_MIPMAP_LINEAR",
    "LINEAR_MIPMAP_LINEAR",
)
"""Filter names; the four ``*_MIPMAP_*`` apply to minification only."""

GL_ENUMS: dict[int, str] = {
    9728: "NEAREST",
    9729: "LINEAR",
    9984: "NEAREST_MIPMAP_NEAREST",
    9985: "LINEAR_MIPMAP_NEAREST",
    9986: "NEAREST_MIPMAP_LINEAR",
    9987: "LINEAR_MIPMAP_LINEAR",
    10497: "REPEAT",
    33648: "MIRRORED_REPEAT",
    33071: "CLAMP_TO_EDGE",
}
"""glTF's numeric sampler values (OpenGL enums) -> names."""


@dataclass(frozen=True)
class Sampler:
    """How a texture is sampled.

    Attributes
    ----------
    wrap_s, wrap_t : str
        One of :data:`WRAP_MODES`, for u and v.
    mag_filter : str
        ``"NEAREST"`` or ``"LINEAR"``.
    min_filter : str
        Any of :data:`FILTERS`; a ``*_MIPMAP_*`` filter makes the GPU build mipmaps.

    The defaults are glTF's wrap (``REPEAT``) and, for the filters glTF leaves to the
    implementation, what three.js' and Blender's importers use (linear, trilinear
    minification).
    """

    wrap_s: str = "REPEAT"
    wrap_t: str = "REPEAT"
    mag_filter: str = "LINEAR"
    min_filter: str = "LINEAR_MIPMAP_LINEAR"

    def __post_init__(self) -> None:
        for key in ("wrap_s", "wrap_t"):
            if getattr(self, key) not in WRAP_MODES:
                raise MeshError(f"sampler {key} = {getattr(self, key)!r}: one of {WRAP_MODES}")
        if self.mag_filter not in FILTERS[:2]:
            raise MeshError(f"sampler mag_filter = {self.mag_filter!r}: NEAREST or LINEAR")
        if self.min_filter not in FILTERS:
            raise MeshError(f"sampler min_filter = {self.min_filter!r}: one of {FILTERS}")

    @property
    def mipmaps(self) -> bool:
        """Whether the minification filter reads mipmaps."""
        return "MIPMAP" in self.min_filter

    def describe(self) -> str:
        """``"wrap REPEAT/CLAMP_TO_EDGE, LINEAR/LINEAR_MIPMAP_LINEAR"`` for reports."""
        wrap = self.wrap_s if self.wrap_s == self.wrap_t else f"{self.wrap_s}/{self.wrap_t}"
        return f"wrap {wrap}, filter {self.mag_filter}/{self.min_filter}"


#: MTL's sampling: repeat unless ``-clamp on``; bilinear with mipmaps (what Blender does).
MTL_SAMPLER = Sampler()


def gltf_sampler(doc: dict | None) -> Sampler:
    """The :class:`Sampler` of a glTF ``samplers[i]`` object (None: the defaults).

    Raises
    ------
    MeshError
        A value that is not one of glTF's enums.
    """
    doc = doc or {}
    names = {}
    for key, field, default in (
        ("wrapS", "wrap_s", 10497),
        ("wrapT", "wrap_t", 10497),
        ("magFilter", "mag_filter", 9729),
        ("minFilter", "min_filter", 9987),
    ):
        value = doc.get(key, default)
        if value not in GL_ENUMS:
            raise MeshError(f"sampler {key} = {value!r} is not a glTF sampler value")
        names[field] = GL_ENUMS[value]
    return Sampler(**names)


# --- images -----------------------------------------------------------------------------------


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """Decode sRGB values in [0, 1] to linear (IEC 61966-2-1), any shape, float64."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def image_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) an encoded image declares in its header, without decoding it; None
    when pillow does not recognize the bytes."""
    from PIL import Image

    try:
        with Image.open(io.BytesIO(data)) as img:
            return int(img.size[0]), int(img.size[1])
    except Exception:  # pillow raises many kinds for bytes that are not an image
        return None


def decode_image(data: bytes, what: str) -> np.ndarray:
    """(h, w, 4) float32 of an encoded image: linear RGB (decoded from sRGB) and alpha,
    row 0 the top, each channel at its real value whatever the storage.

    8- and 16-bit grey (``L``, ``I;16``), grey + alpha (``LA``), palette (``P``, with its
    transparency), RGB and RGBA images are read as what they hold: a 16-bit grey texel of
    32768 is 32768 / 65535, not clipped to white. Alpha is linear.

    Raises
    ------
    MeshError
        Naming ``what``: the bytes are not an image pillow decodes, or are truncated.
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(io.BytesIO(data)) as img:
            img.load()
            return decode_pil(img)
    except MemoryError:
        raise
    except Exception as exc:  # pillow raises many kinds for a broken image
        if isinstance(exc, UnidentifiedImageError):
            detail = "not an image format pillow reads"
        else:
            detail = f"{type(exc).__name__}: {exc}"
        raise MeshError(f"{what}: cannot decode the image ({detail})") from None


def decode_pil(img) -> np.ndarray:
    """(h, w, 4) float32 linear RGB and alpha of a loaded PIL image (see
    :func:`decode_image`). PNG's 16-bit grey arrives as mode ``I;16`` or ``I`` and is
    scaled by 65535."""
    mode = img.mode
    if mode in ("I;16", "I;16B", "I;16L", "I;16N", "I", "F"):
        a = np.asarray(img, dtype=np.float64)
        grey = np.clip(a if mode == "F" else a / 65535.0, 0.0, 1.0)
        rgba = np.stack([grey, grey, grey, np.ones_like(grey)], axis=-1)
    else:
        if mode not in ("RGBA", "RGB", "L", "LA"):
            img = img.convert("RGBA")  # palette (with its transparency), CMYK, ...
        a = np.asarray(img, dtype=np.float64) / 255.0
        if a.ndim == 2:
            a = a[..., None]
        if a.shape[2] in (1, 2):  # grey, grey + alpha
            alpha = a[..., 1:2] if a.shape[2] == 2 else np.ones_like(a[..., :1])
            a = np.concatenate([a[..., :1].repeat(3, axis=2), alpha], axis=2)
        elif a.shape[2] == 3:
            a = np.concatenate([a, np.ones_like(a[..., :1])], axis=2)
        rgba = a
    out = np.empty(rgba.shape, dtype=np.float32)
    out[..., :3] = srgb_to_linear(rgba[..., :3])
    out[..., 3] = rgba[..., 3]
    return out


# --- KHR_texture_transform --------------------------------------------------------------------


def texture_transform(ext: dict) -> np.ndarray:
    """The (3, 3) float64 matrix of a ``KHR_texture_transform`` object, in glTF's UV frame
    (v down): ``T(offset) R(rotation) S(scale)`` with the extension's rotation
    ``[[cos, sin], [-sin, cos]]``.

    Raises
    ------
    MeshError
        A value of the wrong shape or not finite.
    """
    try:
        off = np.asarray(ext.get("offset", (0.0, 0.0)), dtype=np.float64).reshape(2)
        scale = np.asarray(ext.get("scale", (1.0, 1.0)), dtype=np.float64).reshape(2)
        rot = float(ext.get("rotation", 0.0))
    except (TypeError, ValueError):
        raise MeshError(
            f"KHR_texture_transform {ext!r}: offset, rotation, scale must be numbers"
        ) from None
    if not (np.isfinite(off).all() and np.isfinite(scale).all() and math.isfinite(rot)):
        raise MeshError(f"KHR_texture_transform {ext!r}: values must be finite")
    c, s = math.cos(rot), math.sin(rot)
    t = np.array([[1.0, 0.0, off[0]], [0.0, 1.0, off[1]], [0.0, 0.0, 1.0]])
    r = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return t @ r @ np.diag([scale[0], scale[1], 1.0])


def apply_uv_transform(uv: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """(n, 2) float64 ``matrix`` (3, 3) applied to texture coordinates (n, 2). An affine map
    commutes with the barycentric interpolation, so applying it per vertex is exact."""
    return uv @ matrix[:2, :2].T + matrix[:2, 2]


# --- the numpy sampler ------------------------------------------------------------------------


def wrap_index(i: np.ndarray, n: int, mode: str) -> np.ndarray:
    """Texel indices (any shape, int64) wrapped into ``0..n-1`` as OpenGL does for ``mode``."""
    if mode == "REPEAT":
        return np.mod(i, n)
    if mode == "MIRRORED_REPEAT":
        k = np.mod(i, 2 * n)
        return np.where(k < n, k, 2 * n - 1 - k)
    return np.clip(i, 0, n - 1)


def sample(texture: np.ndarray, uv: np.ndarray, sampler: Sampler | None = None) -> np.ndarray:
    """Samples of a texture at texture coordinates, as the GPU takes them where the
    texture is magnified (see the module notes).

    Parameters
    ----------
    texture : (h, w, c) float
        Row 0 the top of the image (v = 1).
    uv : (n, 2) float64
    sampler : Sampler, optional
        Default: glTF's (repeat, linear).

    Returns
    -------
    (n, c) float64
    """
    sampler = sampler or Sampler()
    h, w = texture.shape[:2]
    tex = np.asarray(texture, dtype=np.float64)[::-1]  # row j <-> v = (j + 0.5) / h
    if sampler.mag_filter == "NEAREST":
        i = wrap_index(np.floor(uv[:, 0] * w).astype(np.int64), w, sampler.wrap_s)
        j = wrap_index(np.floor(uv[:, 1] * h).astype(np.int64), h, sampler.wrap_t)
        return tex[j, i]
    x = uv[:, 0] * w - 0.5
    y = uv[:, 1] * h - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    x0i, y0i = x0.astype(np.int64), y0.astype(np.int64)
    i0, i1 = wrap_index(x0i, w, sampler.wrap_s), wrap_index(x0i + 1, w, sampler.wrap_s)
    j0, j1 = wrap_index(y0i, h, sampler.wrap_t), wrap_index(y0i + 1, h, sampler.wrap_t)
    top = (1 - fx) * tex[j0, i0] + fx * tex[j0, i1]
    bottom = (1 - fx) * tex[j1, i0] + fx * tex[j1, i1]
    return (1 - fy) * top + fy * bottom


# --- minification: mipmaps and the level of detail (OpenGL 3.3 §3.8.11) ----------------------


def mip_levels(texture: np.ndarray) -> list[np.ndarray]:
    """The mipmap pyramid the GPU builds (``glGenerateMipmap``) of a (h, w, c) texture,
    row 0 the top: each level the 2x2 box average of the one above (an odd size keeps
    its last row or column, averaged with itself), down to 1x1; float64."""
    out = [np.asarray(texture, dtype=np.float64)]
    while max(out[-1].shape[:2]) > 1:
        a = out[-1]
        h, w = a.shape[:2]
        if h > 1:
            a = np.concatenate([a, a[-1:]]) if h % 2 else a
            a = 0.5 * (a[0::2] + a[1::2])
        if w > 1:
            a = np.concatenate([a, a[:, -1:]], axis=1) if w % 2 else a
            a = 0.5 * (a[:, 0::2] + a[:, 1::2])
        out.append(a)
    return out


#: How :func:`level_of_detail` takes the logarithm: ``"spec"``, or ``"llvmpipe"``.
LOD_RULES: tuple[str, ...] = ("spec", "llvmpipe")
#: The rule the oracle samples with: the specification's (a test may set ``"llvmpipe"``
#: to compare with that renderer to float precision).
LOD_RULE = "spec"


def level_of_detail(
    texture_shape: tuple[int, ...], grad: np.ndarray, rule: str = "spec"
) -> np.ndarray:
    """(n,) float64 lambda = log2(rho) of OpenGL 3.3 §3.8.11, rho the larger of the
    lengths of the window-x and window-y derivatives of the texel coordinates.

    Parameters
    ----------
    texture_shape : (h, w, ...)
    grad : (n, 2, 2) float64
        ``grad[:, 0]`` = (du/dx, dv/dx), ``grad[:, 1]`` = (du/dy, dv/dy) of the texture
        coordinates per pixel.
    rule : {"spec", "llvmpipe"}
        ``spec``: the exact logarithm. ``llvmpipe``: what Mesa llvmpipe computes (the
        approximation the GL allows): ``0.5 * log2(rho^2)`` with log2 taken piecewise
        linear between powers of two (the exponent plus the mantissa minus 1).
    """
    h, w = texture_shape[:2]
    texels = grad * np.array([w, h], dtype=np.float64)
    rho2 = np.maximum((texels[:, 0] ** 2).sum(axis=1), (texels[:, 1] ** 2).sum(axis=1))
    if rule == "llvmpipe":
        mantissa, exponent = np.frexp(rho2)  # rho2 = mantissa 2^exponent, mantissa in [0.5, 1)
        return np.where(rho2 > 0, 0.5 * (exponent - 2.0 + 2.0 * mantissa), -np.inf)
    with np.errstate(divide="ignore"):
        return 0.5 * np.log2(rho2)


def sample_lod(
    texture: np.ndarray,
    uv: np.ndarray,
    sampler: Sampler | None,
    grad: np.ndarray,
    levels: list[np.ndarray] | None = None,
    rule: str | None = None,
) -> np.ndarray:
    """Samples as the GPU takes them with the texture coordinates' derivatives ``grad``
    (see :func:`level_of_detail`; ``rule`` None is :data:`LOD_RULE`): the magnification
    filter on the base level where lambda <= c, else the minification filter, across
    mipmap levels for the ``*_MIPMAP_*`` filters (nearest level: ``ceil(lambda + 0.5) -
    1``; linear: the two levels around lambda, mixed by its fraction).

    Returns
    -------
    (n, c) float64
    """
    sampler = sampler or Sampler()
    lam = level_of_detail(texture.shape, grad, rule or LOD_RULE)
    mip_nearest = sampler.min_filter in ("NEAREST_MIPMAP_NEAREST", "NEAREST_MIPMAP_LINEAR")
    c = 0.5 if sampler.mag_filter == "LINEAR" and mip_nearest else 0.0
    out = sample(texture, uv, sampler)  # magnified: the base level
    minified = lam > c
    if not minified.any():
        return out
    within = "NEAREST" if sampler.min_filter.startswith("NEAREST") else "LINEAR"
    one = Sampler(sampler.wrap_s, sampler.wrap_t, within, within)
    uvm, lm = uv[minified], lam[minified]
    if not sampler.mipmaps:
        out[minified] = sample(texture, uvm, one)
        return out
    levels = levels if levels is not None else mip_levels(texture)
    top = len(levels) - 1
    if sampler.min_filter.endswith("MIPMAP_NEAREST"):
        d = np.clip(np.ceil(lm + 0.5) - 1, 0, top).astype(np.int64)
        got = np.empty((len(lm), texture.shape[2]))
        for k in np.unique(d):  # one pass per level, not per pixel
            at = d == k
            got[at] = sample(levels[k], uvm[at], one)
        out[minified] = got
        return out
    lm = np.clip(lm, 0.0, float(top))
    d0 = np.floor(lm).astype(np.int64)
    frac = (lm - d0)[:, None]
    got = np.empty((len(lm), texture.shape[2]))
    for k in np.unique(d0):
        at = d0 == k
        lo = sample(levels[k], uvm[at], one)
        hi = sample(levels[min(k + 1, top)], uvm[at], one)
        got[at] = (1 - frac[at]) * lo + frac[at] * hi
    out[minified] = got
    return out
