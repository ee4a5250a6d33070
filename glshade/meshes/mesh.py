"""The triangle mesh type every other module takes: plain float64 / int64 arrays."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from glshade.errors import MeshError
from glshade.meshes.texture import Sampler

ALPHA_MODES: tuple[str, ...] = ("OPAQUE", "MASK", "BLEND")
"""glTF's ``alphaMode`` values; MASK discards below :attr:`Mesh.alpha_cutoff`, BLEND is
drawn translucent after the opaque meshes, back to front (``docs/files.md``)."""

CULL_MODES: tuple[str, ...] = ("none", "back")
"""A mesh's own face culling: ``back`` (glTF ``doubleSided: false``) culls its back faces
whatever the scene's ``render.cull`` says; ``none`` leaves it to the scene."""


def _require_finite(a: np.ndarray, what: str, values: str) -> None:
    """Refuse per-vertex rows with NaN or Inf.

    Parameters
    ----------
    a : (n, k) float64 array
        One row per vertex.
    what : str
        The message's start up to the vertex index, e.g. ``"bunny: vertex"``.
    values : str
        What the rows hold, e.g. ``"coordinates"``.

    Raises
    ------
    MeshError
        Naming the first vertex whose row is not finite, its values, and how many are not.
    """
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(
            f"{what} {i} is not finite ({a[i].tolist()}); "
            f"{int(bad.sum())} vertices have NaN or Inf {values}"
        )


@dataclass(frozen=True, eq=False)
class Mesh:
    """An indexed triangle mesh: float64 vertices, int64 faces, and what a file said.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64, indices into ``vertices``
    name : str
        What the mesh is called in messages and reports.
    analytic : dict
        For analytic builtins, what the exact surface is (``{"kind": "sphere", ...}``); the
        ``reference`` method shades with it. Empty for meshes read from files.
    normals : (n, 3) float64 or None
        Vertex normals the file gave (unit length after loading; ``normals = "auto"``
        uses them).
    colors : (n, 3) float64 or None
        Linear RGB vertex colours in [0, 1] (they multiply the material colour ``Cm``).
    uvs : (n, 2) float64 or None
        Texture coordinates, ``(0, 0)`` the bottom-left of :attr:`texture` (glTF's and
        OBJ's v axis both point up after loading). Any finite value: the
        :attr:`sampler`'s wrap modes say what lies outside [0, 1]. Without a texture
        they are carried and unused.
    texture : (h, w, 3) or (h, w, 4) float32 or None
        Linear RGB base-colour texture (and linear alpha, for ``alpha_mode = "MASK"``),
        row 0 the top; needs :attr:`uvs`.
    sampler : Sampler or None
        How :attr:`texture` is sampled (None: glTF's defaults, repeat and linear).
    alpha_mode : str
        One of :data:`ALPHA_MODES`.
    alpha : float
        The material's alpha (glTF ``baseColorFactor[3]``), multiplied by the texture's.
    alpha_cutoff : float
        MASK: pixels whose alpha is below it are not drawn.
    emissive : (3,) tuple of float
        Linear RGB light the surface emits (glTF ``emissiveFactor``), added to the
        intensity I of every method.
    emissive_texture : (h, w, 3) float32 or None
        Linear RGB emissive texture (glTF ``emissiveTexture``), sampled at :attr:`uvs`
        with :attr:`emissive_sampler`; it multiplies :attr:`emissive`. Needs a
        :attr:`texture` (a 1x1 white one where the file has no base-colour texture).
    emissive_sampler : Sampler or None
        How :attr:`emissive_texture` is sampled (None: glTF's defaults).
    cull : str
        One of :data:`CULL_MODES`: ``"back"`` draws only the faces whose winding is
        counter-clockwise on the screen (glTF's one-sided materials).
    material : dict
        Material keys the file set (scene-file names: ``color``, ``specular_color``,
        ``shininess``); the scene's own ``[meshes.material]`` keys win over them.
    source : str or None
        The file the mesh was read from (None for builtins and meshes made in code).
    report : dict
        What the file held: ``{"used": [...], "ignored": [...]}`` (``--explain``).

    Raises
    ------
    MeshError
        Arrays of the wrong shape or kind (strings, complex, ragged), no faces, non-finite
        coordinates or per-vertex values (naming the first bad vertex), a face index out of
        range (naming the face), or optional data whose length or range does not fit.

    See Also
    --------
    glshade.builtin, glshade.load_mesh, glshade.load_meshes : meshes made for you.

    Examples
    --------
    >>> import numpy as np
    >>> import glshade
    >>> tri = glshade.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    >>> tri.vertices.dtype, tri.faces.dtype, tri.bounds.tolist()
    (dtype('float64'), dtype('int64'), [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    >>> glshade.Mesh(np.zeros((3, 3)), np.array([[0, 1, 3]]), name="tri")
    Traceback (most recent call last):
    ...
    glshade.errors.MeshError: tri: face 0 has index out of range ([0, 1, 3]); valid indices are 0..2
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = "mesh"
    analytic: dict = field(default_factory=dict)
    normals: np.ndarray | None = None
    colors: np.ndarray | None = None
    uvs: np.ndarray | None = None
    texture: np.ndarray | None = None
    sampler: Sampler | None = None
    alpha_mode: str = "OPAQUE"
    alpha: float = 1.0
    alpha_cutoff: float = 0.5
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emissive_texture: np.ndarray | None = None
    emissive_sampler: Sampler | None = None
    cull: str = "none"
    material: dict = field(default_factory=dict)
    source: str | None = None
    report: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise MeshError(f"mesh name = {self.name!r} must be a string")
        if not isinstance(self.analytic, dict):
            raise MeshError(f"{self.name}: analytic = {self.analytic!r} must be a dict")
        v = _real_array(self.name, "vertices", self.vertices).astype(np.float64, copy=False)
        f = _real_array(self.name, "faces", self.faces)
        if v.ndim != 2 or v.shape[1] != 3:
            raise MeshError(f"{self.name}: vertices must have shape (n, 3), got {v.shape}")
        if f.size == 0:
            raise MeshError(f"{self.name}: the mesh has no faces; nothing to render")
        if f.ndim != 2 or f.shape[1] != 3:
            raise MeshError(f"{self.name}: faces must have shape (m, 3), got {f.shape}")
        if not np.issubdtype(f.dtype, np.integer):
            if not np.all(np.isfinite(f)) or np.any(f != np.round(f)):
                raise MeshError(f"{self.name}: face indices must be integers")
        _require_finite(v, f"{self.name}: vertex", "coordinates")
        # checked in the given dtype: a float index of 1e30 or a uint64 above 2^63 is named
        # as given, not wrapped (with a RuntimeWarning) by the cast to int64
        bad_f = (f < 0) | (f >= len(v))
        if bad_f.any():
            i = int(np.flatnonzero(bad_f.any(axis=1))[0])
            shown = [int(x) for x in f[i]]
            raise MeshError(
                f"{self.name}: face {i} has index out of range ({shown}); "
                f"valid indices are 0..{len(v) - 1}"
            )
        f = f.astype(np.int64)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        self._check_attributes(len(v))

    def _check_attributes(self, n: int) -> None:
        """Shapes and values of the optional per-vertex data and the texture."""
        s = object.__setattr__
        for key, width in (("normals", 3), ("colors", 3), ("uvs", 2)):
            a = getattr(self, key)
            if a is None:
                continue
            a = np.asarray(a, dtype=np.float64)
            if key == "colors" and a.ndim == 2 and a.shape[1] == 4:
                a = a[:, :3]  # alpha is not shaded
            if a.shape != (n, width):
                raise MeshError(
                    f"{self.name}: {key} must have shape ({n}, {width}), one row per vertex, "
                    f"got {a.shape}"
                )
            _require_finite(a, f"{self.name}: {key} of vertex", key)
            s(self, key, np.ascontiguousarray(a))
        if self.colors is not None and (self.colors.min() < 0.0 or self.colors.max() > 1.0):
            raise MeshError(f"{self.name}: vertex colors must lie in [0, 1]")
        if self.texture is not None:
            t = np.asarray(self.texture, dtype=np.float32)
            if t.ndim != 3 or t.shape[2] not in (3, 4) or t.shape[0] < 1 or t.shape[1] < 1:
                raise MeshError(
                    f"{self.name}: texture must have shape (h, w, 3) or (h, w, 4), got {t.shape}"
                )
            if not np.isfinite(t).all() or t.min() < 0.0 or t.max() > 1.0:
                raise MeshError(f"{self.name}: texture values must be finite, in [0, 1]")
            if self.uvs is None:
                raise MeshError(f"{self.name}: a texture needs texture coordinates (uvs)")
            s(self, "texture", np.ascontiguousarray(t))
        if self.sampler is not None and not isinstance(self.sampler, Sampler):
            raise MeshError(f"{self.name}: sampler must be a glshade.meshes.texture.Sampler")
        if self.alpha_mode not in ALPHA_MODES:
            raise MeshError(f"{self.name}: alpha_mode = {self.alpha_mode!r}: one of {ALPHA_MODES}")
        e = np.asarray(self.emissive, dtype=np.float64)
        if e.shape != (3,) or not np.isfinite(e).all() or (e < 0.0).any():
            raise MeshError(f"{self.name}: emissive = {self.emissive!r} must be 3 numbers >= 0")
        s(self, "emissive", tuple(float(x) for x in e))
        if self.emissive_texture is not None:
            t = np.asarray(self.emissive_texture, dtype=np.float32)
            if t.ndim != 3 or t.shape[2] != 3 or not np.isfinite(t).all() or t.min() < 0.0:
                raise MeshError(
                    f"{self.name}: emissive_texture must be (h, w, 3) finite values >= 0, "
                    f"got shape {t.shape}"
                )
            if self.texture is None:
                raise MeshError(f"{self.name}: an emissive_texture needs a texture (and uvs)")
            s(self, "emissive_texture", np.ascontiguousarray(t))
        if self.emissive_sampler is not None and not isinstance(self.emissive_sampler, Sampler):
            raise MeshError(f"{self.name}: emissive_sampler must be a Sampler")
        if self.cull not in CULL_MODES:
            raise MeshError(f"{self.name}: cull = {self.cull!r}: one of {CULL_MODES}")
        for key in ("alpha", "alpha_cutoff"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
                raise MeshError(f"{self.name}: {key} = {value!r} must be a number in [0, 1]")

    @property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3) float64 corner positions."""
        return gather_rows(self.vertices, self.faces)

    @cached_property
    def used_vertices(self) -> np.ndarray:
        """(k, 3) float64 the vertices some face uses (computed once, read-only)."""
        used = np.zeros(len(self.vertices), dtype=bool)
        used[self.faces.ravel()] = True
        out = self.vertices[used]
        out.setflags(write=False)
        return out

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64 min and max corner of the used vertices (computed once,
        read-only)."""
        used = self.used_vertices
        box = np.stack([used.min(axis=0), used.max(axis=0)])
        box.setflags(write=False)
        return box


def _real_array(name: str, what: str, value: object) -> np.ndarray:
    """``value`` as a numpy array of real numbers (integer or float dtype), else a
    MeshError naming the mesh and what is wrong (strings, complex numbers, ragged lists,
    booleans, objects)."""
    try:
        a = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nesting, unconvertible objects
        raise MeshError(f"{name}: {what} must be an array of numbers ({exc})") from None
    if a.dtype.kind == "O":  # e.g. Decimal or Fraction entries: numbers, if float() takes them
        try:
            a = a.astype(np.float64)
        except (ValueError, TypeError):
            raise MeshError(f"{name}: {what} must be numbers, got Python objects") from None
    if a.dtype.kind == "c":
        raise MeshError(f"{name}: {what} must be real numbers, got complex ({a.dtype})")
    if a.dtype.kind not in "iuf":
        raise MeshError(f"{name}: {what} must be numbers, got dtype {a.dtype}")
    return a


def gather_rows(rows: np.ndarray, index: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``rows[index]`` for a C-contiguous (n, k) array, gathered as whole k-item records
    (several times faster than numpy's per-element fancy indexing of 2-D rows), into
    ``out`` (C-contiguous, ``index.shape + (k,)``, the same dtype) when given."""
    rows = np.ascontiguousarray(rows)
    record = np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))
    # flat views on both sides: numpy refuses the dtype change on some 2-D layouts (a
    # fancy-indexed result follows the index array's memory order)
    src = rows.reshape(-1).view(record)
    if out is None:
        out = src[np.ravel(index)]
        return out.view(rows.dtype).reshape(np.shape(index) + rows.shape[1:])
    np.take(src, np.ravel(index), out=out.reshape(-1).view(record))
    return out
