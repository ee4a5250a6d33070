"""A float64 numpy evaluation of every method at pixel centres (no OpenGL).

It is the oracle the tests compare the GPU against: the same SPEC §3 formulas, written
once more directly in numpy, at the centres of the same pixels, for small meshes
(``samples = 0``; back faces culled where the scene or the mesh asks). Vectorized over
pixels x triangles in chunks. Meshes of glTF ``alphaMode BLEND`` are composited as the
renderer draws them: after the opaque ones, farthest centroid first, each over what
lies behind it at the pixel, ``a c + (1 - a) dst``.

This module rasterizes and lights; each method's own numpy (its ``evaluate``, see
:class:`glshade.methods.Method`) turns the covered pixels of a mesh, given as a
:class:`Pixels`, into colours. A method without one cannot be evaluated here.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from glshade.errors import RenderError
from glshade.geometry import keypoints, normals, orient, raycast, shadowing, surface
from glshade.methods import registry
from glshade.methods.lighting import ModelMaterial
from glshade.methods.reference import exact_normal
from glshade.scene import camera as camera_mod
from glshade.scene import spot
from glshade.scene.ground import with_ground
from glshade.scene.model import Light, Material, RenderSettings, Scene, SceneMesh

HALF_EPS = 1e-6  # the shader's HALF_EPS
#: A shadow ray ignores hits nearer than this many scene diagonals (its own surface).
SHADOW_EPS = 1e-6


@dataclass
class CpuImage:
    """Result of :func:`render`.

    color : (h, w, 4) float64; covered : (h, w) bool; ambiguous : (h, w) bool — pixel
    centres within ``edge_tol`` pixels of a triangle edge, where GPU and numpy coverage may
    legitimately differ; tri : (h, w) int64 triangle index (-1 background), into the
    concatenation of the scene's meshes; bary : (h, w, 3) float64 the barycentrics used.
    """

    color: np.ndarray
    covered: np.ndarray
    ambiguous: np.ndarray
    tri: np.ndarray
    bary: np.ndarray


def to_light(light: Light, points: np.ndarray) -> np.ndarray:
    """Unit L at points (..., 3): constant for a directional light, 0 exactly at a point
    or spot light's position."""
    if light.type == "directional":
        return np.broadcast_to(light.to_light, points.shape)
    L = np.asarray(light.position) - points
    ln = np.linalg.norm(L, axis=-1, keepdims=True)
    return np.where(ln > 0, L / np.where(ln > 0, ln, 1), 0.0)


def lighting(
    N,
    p,
    lights,
    material: Material,
    view_eye,
    view_dir,
    finite,
    *,
    diffuse: bool = True,
    specular: bool = True,
    specular_term=None,
    diffuse_term=None,
    cm=None,
    model=None,
    visibility=None,
):
    """I of SPEC §3 for normals N (..., 3) at points p (..., 3), float64.

    ``diffuse=False`` leaves out the ambient and diffuse terms, ``specular=False`` the
    specular one (the gate ``d > 0`` is this N's own N.L either way); ``specular_term(x)``
    replaces ``x**n`` for x = clamp(N.H, 0, 1) in [0, 1] and ``diffuse_term(x)`` replaces
    d = x = clamp(N.L, 0, 1) (the gate then reads the replaced d), as the GLSL hooks
    ``method_specular`` and ``method_diffuse`` do; ``cm`` (..., 3) replaces the
    material colour (a per-pixel Cm: vertex colours, texture). ``model``: a method's own
    :class:`~glshade.methods.lighting.LightingModel`, whose ``evaluate`` gives each light's
    term instead of SPEC §3's (``diffuse=False`` then sets kd and ka to 0, ``specular=False``
    ks, as ``shade_specular`` / ``shade_diffuse`` of ``shaders/model.glsl``); ``visibility``
    (..., lights) multiplies each light's diffuse and specular terms (its shadow, SPEC §8).
    """
    if model is not None and not model.stock:
        return _model_lighting(N, p, lights, material, view_eye, view_dir, finite, model,
                               diffuse=diffuse, specular=specular, cm=cm,
                               visibility=visibility)  # fmt: skip
    Cm = np.asarray(material.color) if cm is None else np.asarray(cm)
    Cs = np.asarray(material.specular_color)
    out = np.broadcast_to(Cm * material.ambient * diffuse, N.shape).copy()
    if finite:
        V = view_eye - p
        V = V / np.maximum(np.linalg.norm(V, axis=-1, keepdims=True), 1e-300)
    else:
        V = np.broadcast_to(view_dir, N.shape)
    for j, light in enumerate(lights):
        L = to_light(light, p)
        d = np.clip(np.einsum("...k,...k->...", N, L), 0.0, 1.0)
        if diffuse_term is not None:
            d = diffuse_term(d)
        c = material.diffuse * d[..., None] * Cm * diffuse
        if material.has_specular and specular:
            h = L + V
            hl = np.linalg.norm(h, axis=-1, keepdims=True)
            H = h / np.where(hl > HALF_EPS, hl, 1.0)
            x = np.clip(np.einsum("...k,...k->...", N, H), 0.0, 1.0)
            s = x**material.shininess if specular_term is None else specular_term(x)
            s = np.where((d > 0) & (hl[..., 0] > HALF_EPS), s, 0.0)
            c = c + material.specular * s[..., None] * Cs
        if light.type == "spot":  # the cone (and falloff) scales both terms
            c = c * spot.light_factor(light, p)[..., None]
        if visibility is not None:
            c = c * visibility[..., j, None]
        out = out + light.radiance * c
    return out


def _view(p, N, view_eye, view_dir, finite) -> np.ndarray:
    """Unit V at points p (..., 3): towards the eye, or the orthographic camera's constant."""
    if finite:
        V = view_eye - p
        return V / np.maximum(np.linalg.norm(V, axis=-1, keepdims=True), 1e-300)
    return np.broadcast_to(view_dir, np.shape(N))


def _model_lighting(N, p, lights, material, view_eye, view_dir, finite, model, *,
                    diffuse: bool, specular: bool, cm, visibility=None) -> np.ndarray:  # fmt: skip
    """:func:`lighting` with a method's own model: ``Cm ka + sum Il factor model(...)``."""
    if model.evaluate is None:
        raise RenderError(f"lighting model {model.name!r} has no numpy evaluation")
    m = ModelMaterial.of(material, cm)
    m = replace(m, diffuse=m.diffuse * diffuse, specular=m.specular * specular)
    out = np.broadcast_to(m.color * material.ambient * diffuse, np.shape(N)).copy()
    V = _view(p, N, view_eye, view_dir, finite)
    for k, light in enumerate(lights):  # a handful of lights, each vectorized over points
        L = np.broadcast_to(to_light(light, p), np.shape(N))
        c = np.asarray(model.evaluate(N, L, V, light, m), dtype=np.float64)
        if light.type == "spot":
            c = c * spot.light_factor(light, p)[..., None]
        if visibility is not None:
            c = c * np.asarray(visibility)[..., k, None]
        out = out + light.radiance * c
    return out


def rasterize(
    triangles: np.ndarray,
    frame,
    size,
    screen: bool,
    edge_tol: float = 1e-3,
    chunk: int = 64,
    cull: np.ndarray | None = None,
):
    """Nearest triangle and barycentrics at every pixel centre.

    Parameters
    ----------
    triangles : (m, 3, 3) float64 world positions.
    cull : (m,) bool, optional
        Triangles whose back face is culled: where one is clockwise on the screen (GL's
        counter-clockwise front faces), it covers nothing.

    Returns
    -------
    tri (h, w) int64, bary (h, w, 3) float64, ambiguous (h, w) bool
    """
    w, h = size
    win = camera_mod.project(frame, triangles, size)  # (m, 3, 3): x, y, clip w
    # window depth via clip z / w
    p = np.concatenate([triangles, np.ones(triangles.shape[:2] + (1,))], axis=-1)
    clip = p @ frame.view_projection.T
    with np.errstate(divide="ignore", invalid="ignore"):  # eye-plane corners: w = 0
        zndc = clip[..., 2] / clip[..., 3]
    ys, xs = np.mgrid[0:h, 0:w]
    px = (xs + 0.5).ravel()
    py = (ys + 0.5).ravel()
    best = np.full(px.shape, np.inf)
    tri = np.full(px.shape, -1, dtype=np.int64)
    bary = np.zeros(px.shape + (3,))
    amb = np.zeros(px.shape, dtype=bool)
    for start in range(0, len(triangles), chunk):  # bounded memory, not per triangle
        sl = slice(start, start + chunk)
        x, y, cw = win[sl, :, 0], win[sl, :, 1], win[sl, :, 2]
        x0, x1, x2 = x[:, 0, None], x[:, 1, None], x[:, 2, None]
        y0, y1, y2 = y[:, 0, None], y[:, 1, None], y[:, 2, None]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        ok = (np.abs(area[:, 0]) > 1e-12) & (cw > 0).all(axis=1)
        if cull is not None:  # window y points down: counter-clockwise is area < 0
            ok &= ~(cull[sl] & (area[:, 0] > 0))
        safe = np.where(np.abs(area) > 1e-12, area, 1.0)
        l0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) / safe
        l1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) / safe
        l2 = 1.0 - l0 - l1
        lam = np.stack([l0, l1, l2], axis=-1)  # (c, n, 3)
        # distance in pixels to each edge line = lambda * (2 area / edge length)
        edges = np.stack(
            [np.hypot(x2 - x1, y2 - y1), np.hypot(x0 - x2, y0 - y2), np.hypot(x1 - x0, y1 - y0)],
            axis=-1,
        )  # (c, 1, 3)
        dist = lam * np.abs(area)[..., None] / np.maximum(edges, 1e-300)
        inside = ok[:, None] & (lam >= 0).all(axis=-1)
        near_edge = (
            ok[:, None] & (dist > -edge_tol).all(axis=-1) & (np.abs(dist) < edge_tol).any(axis=-1)
        )
        z = np.einsum("cnk,ck->cn", lam, zndc[sl])
        z = np.where(inside, z, np.inf)
        k = np.argmin(z, axis=0)
        zk = z[k, np.arange(len(px))]
        closer = zk < best
        best = np.where(closer, zk, best)
        tri = np.where(closer, start + k, tri)
        lam_k = lam[k, np.arange(len(px))]
        if not screen:
            with np.errstate(divide="ignore", invalid="ignore"):  # only where not inside
                lw = lam_k / cw[k]
                lam_k = lw / lw.sum(axis=-1, keepdims=True)
        bary = np.where(closer[:, None], lam_k, bary)
        amb |= near_edge.any(axis=0)
    return tri.reshape(h, w), bary.reshape(h, w, 3), amb.reshape(h, w)


@dataclass(eq=False)
class Pixels:
    """The covered pixels of one mesh, for a method's numpy ``evaluate(px)``.

    Attributes
    ----------
    item : SceneMesh
    triangles : (m, 3, 3) float64
        The mesh's corner positions (world).
    idx : (n,) int64
        Triangle of each pixel.
    b : (n, 3) float64
        Barycentrics of each pixel centre (perspective-correct or screen, as rendered).
    lights : tuple of Light
    eye : (3,) float64
        The eye (world); ``view_dir`` (3,) the constant V of an orthographic camera.
    finite : bool
        Perspective camera (V per point) or not.
    settings : RenderSettings
    unnormalized_lee_jen : bool
        The render option of the same name.
    shadowed : tuple of bool
        Per light, whether it casts shadows here (it has a map on the GPU).
    occluders : (k, 3, 3) float64
        Every triangle of the scene, what the shadow rays are cast against.
    uv_grad : (n, 2, 2) float64 or None
        The texture coordinates' window derivatives at each pixel, as the GPU's
        ``dFdx`` / ``dFdy`` take them (:func:`uv_gradients`), for textured meshes.
    """

    item: SceneMesh
    triangles: np.ndarray
    idx: np.ndarray
    b: np.ndarray
    lights: tuple[Light, ...]
    eye: np.ndarray
    view_dir: np.ndarray
    finite: bool
    settings: RenderSettings
    unnormalized_lee_jen: bool = False
    shadowed: tuple[bool, ...] = ()
    occluders: np.ndarray | None = None
    uv_grad: np.ndarray | None = None
    _cache: dict = field(default_factory=dict, repr=False)

    def visibility_at(self, points: np.ndarray) -> np.ndarray | None:
        """(..., lights) float64 each light's visibility at points (..., 3) by ray casting
        against :attr:`occluders` (1 for a light that casts no shadow); None where no
        light does."""
        if not any(self.shadowed):
            return None
        assert self.occluders is not None, "render() gives the occluders with shadows"
        lo, hi = self.occluders.min(axis=(0, 1)), self.occluders.max(axis=(0, 1))
        t_min = SHADOW_EPS * float(np.linalg.norm(hi - lo))
        out = np.ones((*np.shape(points)[:-1], len(self.lights)))
        for j, light in enumerate(self.lights):
            if self.shadowed[j]:
                out[..., j] = raycast.visibility(light, points, self.occluders, t_min)
        return out

    @cached_property
    def visibility(self) -> np.ndarray | None:
        """(n, lights) float64 each light's visibility at each pixel's surface point (the
        GPU looks shadows up at the pixel in every method but the vertex-lit ones)."""
        return self.visibility_at(self.positions)

    @property
    def material(self) -> Material:
        material = self.item.material
        assert material is not None, "SceneMesh fills a missing material from the file"
        return material

    @cached_property
    def positions(self) -> np.ndarray:
        """(n, 3) float64 the surface point of each pixel (barycentric mix of corners)."""
        return np.einsum("nk,nkc->nc", self.b, self.triangles[self.idx])

    def _normals(self) -> tuple[np.ndarray, np.ndarray]:
        if "vn" not in self._cache:
            mesh = self.item.mesh
            self._cache["vn"] = normals.corner_normals(
                mesh.vertices, mesh.faces, self.item.normal_rule, **self.item.normal_options
            )
        return self._cache["vn"]

    @property
    def vertex_normals(self) -> np.ndarray:
        """(m, 3, 3) float64 unit vertex normals at the corners (the mesh's rule)."""
        return self._normals()[0]

    @property
    def face_normals(self) -> np.ndarray:
        """(m, 3) float64 unit face normals."""
        return self._normals()[1]

    @cached_property
    def keypoint_normals(self) -> np.ndarray:
        """(m, 6, 3) float64 the six keypoint normals n0..n5 (SPEC §1)."""
        vn, fn = self._normals()
        return keypoints.keypoint_normals(self.triangles, vn, fn, self.item.midpoints)

    def phong_normals(self) -> np.ndarray:
        """(n, 3) float64 the vertex normals interpolated and renormalized."""
        N = np.einsum("nk,nkc->nc", self.b, self.vertex_normals[self.idx])
        return N / np.linalg.norm(N, axis=1, keepdims=True)

    def to_light(self, light: Light, points: np.ndarray) -> np.ndarray:
        """Unit L of ``light`` at points (..., 3) (see :func:`to_light`)."""
        return to_light(light, points)

    def texcoords(self) -> np.ndarray:
        """(n, 2) float64 the mesh's texture coordinates at the pixels (b-weighted, as the
        GLSL ``surface_uv()``)."""
        uvs = self.item.mesh.uvs
        if uvs is None:
            raise RenderError(f"{self.item.mesh.name}: no texture coordinates")
        return np.einsum("nk,nkc->nc", self.b, uvs[self.item.mesh.faces[self.idx]])

    def to_eye(self, points: np.ndarray) -> np.ndarray:
        """Unit V at points (..., 3): towards the eye, or the orthographic camera's constant
        (the GLSL ``to_eye(p)``)."""
        return np.array(_view(points, points, self.eye, self.view_dir, self.finite))

    @property
    def surface_color(self) -> bool:
        """Whether Cm varies per pixel (vertex colours or a base-colour texture)."""
        return self.item.mesh.colors is not None or self.item.mesh.texture is not None

    @cached_property
    def material_color(self) -> np.ndarray:
        """(n, 3) float64 Cm at each pixel: the material colour times the interpolated
        vertex colour and the bilinear texture sample (:mod:`glshade.geometry.surface`)."""
        color = np.asarray(self.material.color, dtype=np.float64)
        return surface.pixel_colors(self.item.mesh, color, self.idx, self.b, self.uv_grad)

    def lighting(self, N: np.ndarray, p: np.ndarray, **terms) -> np.ndarray:
        """SPEC §3's I for normals N (..., 3) at points p (..., 3) with this mesh's
        material, the scene's lights and eye (keywords: see :func:`lighting`). At the
        pixels (N of shape (n, 3)) Cm is the per-pixel :attr:`material_color`."""
        at_pixels = np.shape(N) == (len(self.idx), 3)
        if self.surface_color and "cm" not in terms and at_pixels:
            terms["cm"] = self.material_color
        terms.setdefault("model", registry.get_method(self.settings.method).lighting_model)
        if any(self.shadowed) and "visibility" not in terms:  # at the pixel, or at p
            terms["visibility"] = self.visibility if at_pixels else self.visibility_at(p)
        return lighting(
            N, p, self.lights, self.material, self.eye, self.view_dir, self.finite, **terms
        )


def window_bary(win: np.ndarray, x: np.ndarray, y: np.ndarray, screen: bool) -> np.ndarray:
    """(n, 3) float64 barycentrics of window points (x, y) (n,) in triangles ``win``
    (n, 3, 3) of window (x, y, clip w), inside or outside them: screen-linear, or
    perspective-correct (each weight over its corner's w, renormalized)."""
    x0, x1, x2 = win[:, 0, 0], win[:, 1, 0], win[:, 2, 0]
    y0, y1, y2 = win[:, 0, 1], win[:, 1, 1], win[:, 2, 1]
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    safe = np.where(np.abs(area) > 1e-300, area, 1.0)
    l0 = ((x1 - x) * (y2 - y) - (x2 - x) * (y1 - y)) / safe
    l1 = ((x2 - x) * (y0 - y) - (x0 - x) * (y2 - y)) / safe
    lam = np.stack([l0, l1, 1.0 - l0 - l1], axis=-1)
    if screen:
        return lam
    lw = lam / win[:, :, 2]
    return lw / lw.sum(axis=-1, keepdims=True)


def uv_gradients(
    mesh,
    triangles: np.ndarray,
    idx: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    frame,
    size,
    screen: bool,
) -> np.ndarray:
    """(n, 2, 2) float64 the window derivatives of the texture coordinates at pixels
    (rows, cols) of triangles ``idx``, as GLSL's fine ``dFdx`` / ``dFdy`` take them (what
    Mesa llvmpipe computes): within the pixel's 2x2 quad (GL's, counted from the
    bottom-left), the difference across the quad's two columns in the pixel's own row,
    and across its two rows in the pixel's own column, of the coordinates interpolated
    over the pixel's triangle (extended past its edges). ``[:, 0]`` is d/dx, ``[:, 1]``
    d/dy (window y up)."""
    h = size[1]
    win = camera_mod.project(frame, triangles[idx], size)
    corner_uv = mesh.uvs[mesh.faces[idx]]

    def uv_at(x, y):
        return np.einsum("nk,nkc->nc", window_bary(win, x, y, screen), corner_uv)

    x, y = cols + 0.5, rows + 0.5  # the window frame of camera.project: y down
    left = x - cols % 2
    bottom = y + (h - 1 - rows) % 2
    dx = uv_at(left + 1.0, y) - uv_at(left, y)
    dy = uv_at(x, bottom - 1.0) - uv_at(x, bottom)
    return np.stack([dx, dy], axis=1)


def _alpha_mask(mesh, sel, tri, bary, first, color, background) -> None:
    """alphaMode MASK: the pixels of ``sel`` whose alpha is below the cutoff show the
    background and are not covered (``tri`` -1), as the GPU's discard leaves them. What
    lies behind them is not looked at: the oracle keeps one triangle per pixel."""
    alpha = surface.pixel_alpha(mesh, tri[sel] - first, bary[sel])
    drop = np.zeros_like(sel)
    drop[sel] = alpha < mesh.alpha_cutoff
    color[drop] = background
    tri[drop] = -1


def cast_shadows(lights: tuple[Light, ...], items: list[SceneMesh]) -> tuple[bool, ...]:
    """Per light, whether it casts shadows: it asks for them and the scene can occlude
    (the GPU's rule, :func:`glshade.geometry.shadowing.can_occlude`)."""
    if not any(li.shadows for li in lights):
        return tuple(False for _ in lights)
    occludes, _ = shadowing.can_occlude([(it.mesh.vertices, it.mesh.faces) for it in items])
    return tuple(li.shadows and occludes for li in lights)


def render(scene: Scene, edge_tol: float = 1e-3, unnormalized_lee_jen: bool = False) -> CpuImage:
    """Evaluate ``scene.render.method`` in float64 at every pixel centre.

    Raises
    ------
    RenderError
        The method has no numpy evaluation.
    """
    scene = with_ground(scene)  # [render] ground = true: one more mesh, as on the GPU
    settings = scene.render
    method = registry.get_method(settings.method, "render.method")
    if method.evaluate is None:
        raise RenderError(
            f"method {method.name!r} ({method.origin}) has no numpy evaluation; "
            "glshade.cpu cannot render it"
        )
    size = settings.size
    frame = camera_mod.resolve(scene.camera, scene.bounds, size, scene.points)
    finite = not frame.camera.orthographic
    eye, vdir = frame.eye, -frame.forward
    lights = tuple(scene.lights)
    items = [orient.oriented(item) for item in scene.meshes]  # as the renderer draws them
    tris = [item.mesh.vertices[item.mesh.faces] for item in items]
    shadowed = cast_shadows(lights, items)
    occluders = np.concatenate(tris) if any(shadowed) else None
    culls = [
        np.full(len(t), "back" in (settings.cull, it.mesh.cull))
        for it, t in zip(items, tris, strict=True)
    ]
    base = np.cumsum([0] + [len(t) for t in tris])
    screen = settings.barycentrics == "screen"
    h, w = size[1], size[0]
    color = np.zeros((h, w, 4))
    color[:] = settings.background
    view = (lights, eye, vdir, finite, settings, unnormalized_lee_jen)
    evaluate = method.evaluate

    def shade(k: int, sel: np.ndarray, idx: np.ndarray, b: np.ndarray) -> np.ndarray:
        mesh, grad = items[k].mesh, None
        if mesh.texture is not None:
            rows, cols = np.nonzero(sel)
            grad = uv_gradients(mesh, tris[k], idx, rows, cols, frame, size, screen)
        px = Pixels(items[k], tris[k], idx, b, *view, shadowed=shadowed, occluders=occluders,
                    uv_grad=grad)  # fmt: skip
        return evaluate(px) + surface.pixel_emissive(mesh, idx, b, grad)

    # the opaque meshes (alphaMode OPAQUE and MASK), with the depth test
    opaque = [k for k, it in enumerate(items) if it.mesh.alpha_mode != "BLEND"]
    tri = np.full((h, w), -1, dtype=np.int64)
    bary, amb = np.zeros((h, w, 3)), np.zeros((h, w), dtype=bool)
    op_tris = np.concatenate([tris[k] for k in opaque]) if opaque else np.zeros((0, 3, 3))
    op_cull = np.concatenate([culls[k] for k in opaque]) if opaque else np.zeros(0, bool)
    if opaque:
        local, bary, amb = rasterize(op_tris, frame, size, screen, edge_tol, cull=op_cull)
        first = 0
        for k in opaque:
            m = len(tris[k])
            sel = (local >= first) & (local < first + m)
            tri[sel] = local[sel] - first + base[k]
            color[sel, :3] = shade(k, sel, local[sel] - first, bary[sel])
            color[sel, 3] = 1.0
            mesh = items[k].mesh
            if mesh.alpha_mode == "MASK" and mesh.texture is not None:
                _alpha_mask(mesh, sel, tri, bary, base[k], color, settings.background)
            first += m
    # alphaMode BLEND: each mesh, farthest centroid first, over the opaque ones where it is
    # in front of them (depth test, no depth writes): a c + (1 - a) dst
    blended = [k for k, it in enumerate(items) if it.mesh.alpha_mode == "BLEND"]
    blended.sort(
        key=lambda k: -float(np.dot(items[k].mesh.used_vertices.mean(0) - eye, frame.forward))
    )
    n = len(op_tris)
    for k in blended:
        both = np.concatenate([op_tris, tris[k]])
        got, b2, amb2 = rasterize(
            both, frame, size, screen, edge_tol, cull=np.concatenate([op_cull, culls[k]])
        )
        sel = got >= n
        idx, b = got[sel] - n, b2[sel]
        a = surface.pixel_alpha(items[k].mesh, idx, b)[:, None]
        color[sel, :3] = a * shade(k, sel, idx, b) + (1.0 - a) * color[sel, :3]
        color[sel, 3] = a[:, 0] + (1.0 - a[:, 0]) * color[sel, 3]
        amb |= amb2
    return CpuImage(color, tri >= 0, amb, tri, bary)


__all__ = ["CpuImage", "Pixels", "exact_normal", "lighting", "rasterize", "render", "to_light"]
