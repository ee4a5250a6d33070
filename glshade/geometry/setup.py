"""The numpy setup of a render: scene + GL limits -> per-draw plans -> upload arrays.

No OpenGL here: the renderer, the bench and the tests all call it.

1. :func:`plan_scene`: the frame, the recentring offset, the lights in shader order, and
   per mesh a :class:`DrawPlan` (its :class:`~glshade.methods.Method` and the
   :class:`~glshade.methods.variant.Variant` of shader paths it compiles).
2. :func:`setup_draw`: one draw's arrays — :func:`geometry` (weld and winding, normals,
   keypoints), :func:`shading` (the method's per-triangle data, written as float32
   straight into the :class:`~glshade.gpu.layout.Staging` upload arrays) and
   :func:`~glshade.gpu.layout.corner_records` (per-corner positions and normals).
   Everything is float64 until that write.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property, partial

import numpy as np

from glshade.geometry import keypoints, normals, orient, parallel, shadowing, surface
from glshade.gpu.layout import Alloc, Staging, corner_records
from glshade.gpu.limits import GLLimits
from glshade.methods import registry, walia_singh
from glshade.methods.base import Method, SetupArgs, Shading
from glshade.methods.variant import Variant, choose_variant, ordered_lights
from glshade.scene import camera as camera_mod
from glshade.scene.camera import Frame
from glshade.scene.ground import with_ground
from glshade.scene.model import Light, Material, Scene, SceneMesh


@dataclass(frozen=True, eq=False)
class Geometry:
    """A mesh after the normal setup, in the recentred frame.

    Attributes
    ----------
    corners : CornerRows
        Corner positions minus ``offset``, component-major block by block (see
        :attr:`triangles` for the (m, 3, 3) array).
    face : (m, 3) float64
        Unit face normals.
    corner : (m, 3, 3) float64 or None
        Unit vertex normals at the corners, when the setup formed them this way; the
        keypoint methods on a mesh with no degenerate face skip it and gather the vertex
        normals straight into :attr:`keypoint_rows` (:attr:`normals` gives them either way).
    serpentine : (m, 3) bool or None
        Edges where the quadratic midpoint rule was asked for (with the keypoints).
    keypoint_rows : BlockRows or None
        The six keypoint normals n0..n5 (only computed for ``lee-jen`` and
        ``walia-singh``) as the setup keeps them: (3, 6, k) float64 component-major
        ``[component, keypoint, triangle]`` block by block, the layout the relight kernel
        reads. See :meth:`keypoint_block`, and :attr:`keypoints` for the (m, 6, 3) array.
    """

    corners: normals.CornerRows
    face: np.ndarray
    corner: np.ndarray | None = None  # (m, 3, 3) vertex normals, when computed that way
    serpentine: np.ndarray | None = None
    keypoint_rows: parallel.BlockRows | None = None

    @property
    def count(self) -> int:
        return self.corners.count

    @cached_property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3) float64 corner positions, triangle-major (assembled from
        :attr:`corners` on first use; the setup itself reads only the rows)."""
        return self.corners.triangles()

    @cached_property
    def normals(self) -> np.ndarray:
        """(m, 3, 3) float64 unit vertex normals at the corners (from
        :attr:`keypoint_rows` on first use when the setup wrote them only there)."""
        if self.corner is not None:
            return self.corner
        kn = self.keypoints
        assert kn is not None, "the setup writes the vertex normals to one or the other"
        return kn[:, :3]

    def keypoint_block(self, sl: slice) -> np.ndarray:
        """(3, 6, k) keypoint normals of the triangles ``sl``, component-major (the stored
        block when ``sl`` is one, else a copy)."""
        assert self.keypoint_rows is not None, "keypoint normals are only set up when asked"
        return self.keypoint_rows.block(sl)

    @cached_property
    def keypoints(self) -> np.ndarray | None:
        """(m, 6, 3) float64 keypoint normals n0..n5 (assembled from :attr:`keypoint_rows`
        on first use), or None when they were not computed."""
        return None if self.keypoint_rows is None else self.keypoint_rows.stacked()


def geometry(
    item: SceneMesh,
    offset: np.ndarray,
    with_keypoints: bool,
    scale: float = 1.0,
    keypoint_sink: Callable[[slice, np.ndarray, np.ndarray], object] | None = None,
) -> Geometry:
    """Normals (and the six keypoint normals when asked) of one scene mesh (welded and
    re-wound first where it orients, :func:`glshade.geometry.orient.oriented`), in the frame
    ``(p - offset) / scale`` (the plan's: recentred and rescaled to O(1), so that neither
    the float64 cross products here nor the float32 shader over- or underflow at 1e±150).

    The per-triangle steps run block by block on the setup's threads
    (:mod:`glshade.geometry.parallel`); the result is the same as one whole-array pass. The keypoint
    normals are computed and kept component-major, block by block
    (:attr:`Geometry.keypoint_rows`); or, with ``keypoint_sink``, handed to
    ``keypoint_sink(slice, keypoints (3, 6, k), corners (3, 3, k))`` in the setup's threads
    as each block is formed, and not kept (a block-sized buffer a thread instead of 144
    bytes a triangle; :attr:`Geometry.keypoint_rows` is None).
    """
    item = orient.oriented(item)
    mesh = item.mesh
    faces = mesh.faces
    rule = item.normal_rule
    known = orient.welded_faces(item)  # the weld found while orienting, if it was
    weld = None
    if known is None and rule != "file":  # the weld (one thread) runs beside the gather
        assert item.weld is not None, "SceneMesh fills a missing weld (by the mesh's source)"
        weld = parallel.start(normals.weld_faces, mesh.vertices, faces, item.weld)
    index = normals.corner_index(faces)  # (3, m): the corners' gathers and sums read it
    corners = normals.CornerRows.gather(mesh.vertices, faces, offset, scale, index)
    vn = normals.vertex_normals(
        mesh.vertices,
        faces,
        rule,
        corners,
        welded=known if weld is None else weld(),
        index=index,
        **item.normal_options,
    )
    del index  # vn.index holds it when the weld left the faces as they are
    if not with_keypoints or not vn.plain:
        corner, face = normals.corner_normals(mesh.vertices, faces, rule, corners, vn)
    else:  # the corner normals go straight into the keypoint blocks, component-major
        corner, face = None, vn.face
    if not with_keypoints:
        return Geometry(corners, face, corner)
    keypoints.check_mode(item.midpoints)
    m = corners.count
    serp = np.empty((m, 3), dtype=bool)
    rows = parallel.BlockRows.empty(m, 6) if keypoint_sink is None else None
    scratch: dict[int, np.ndarray] = {}  # with a sink: each thread's block of keypoints

    def keypoint_rows(sl: slice) -> np.ndarray:
        if rows is not None:
            return rows.blocks[(sl.start, sl.stop)]
        got = scratch.get(threading.get_ident())
        if got is None or got.shape[2] < sl.stop - sl.start:
            got = scratch[threading.get_ident()] = np.empty((3, 6, sl.stop - sl.start))
        return got[:, :, : sl.stop - sl.start]

    columns = None  # the welded vertex of every corner, corner-major
    if corner is None:
        columns = vn.index if vn.index is not None else normals.corner_index(vn.welded)

    def block(sl: slice) -> None:
        kn = keypoint_rows(sl)
        if columns is not None:  # no corner normals formed: gather the vertex normals
            normals.take_rows(vn.rows, columns, sl, kn[:, :3])
        else:
            assert corner is not None, "one or the other"
            kn[:, :3] = corner[sl].transpose(2, 1, 0)
        p = corners.block(sl)
        serp[sl].T[...] = keypoints.midpoint_rows(
            p, kn[:, :3], face[sl].T, item.midpoints, kn[:, 3:]
        )
        if keypoint_sink is not None:
            keypoint_sink(sl, kn, p)

    parallel.for_blocks(m, block)
    return Geometry(corners, face, corner, serp, rows)


def shading(
    variant: Variant,
    geom: Geometry,
    lights: tuple[Light, ...],
    material: Material,
    frame: Frame,
    offset: np.ndarray,
    *,
    out: tuple[np.ndarray | None, np.ndarray | None] | None = None,
    cache: dict | None = None,
    on_block: Callable[[slice], object] | None = None,
    scale: float = 1.0,
    eye_only: bool = False,
) -> Shading:
    """Per-triangle data of a draw (the method's :meth:`~glshade.methods.Method.setup`):
    also the relight step for methods whose data depend on the lights.

    ``flat``: face normal and centroid; ``lee-jen``: the six control *vectors* of
    Equation 1 applied to the keypoint normals; ``walia-singh``: per light the six diffuse
    and (when specular) six specular control values, plus culling flags.

    Parameters
    ----------
    offset, scale
        The frame of ``geom``'s positions: ``(p - offset) / scale`` (:func:`geometry`'s).
    out : (tri, flags), optional
        Arrays to write into instead of new float64 / uint32 ones: ``tri`` (m, k >=
        ``variant.tri_floats``), for instance float32 views into the upload buffer, and
        ``flags`` (m,) uint32. Values are computed in float64 and cast on the write.
    cache : dict, optional
        Kept by the caller between calls on the same geometry and frame: what does not
        depend on the lights (the perspective eye's per-keypoint terms) is computed once
        and stored here, so a relight only does the per-light work.
    on_block : callable, optional
        ``on_block(slice)`` is called in the calling thread as each block of triangles is
        written into ``out``, in order, by methods that write block by block
        (:func:`glshade.geometry.parallel.for_blocks`'s ``done``): a relight uploads
        finished blocks while later ones are computed.
    eye_only : bool
        Only the eye moved since the last call into ``out`` with this ``cache`` (see
        :attr:`glshade.methods.base.SetupArgs.eye_only`).
    """
    m = geom.count
    floats = variant.upload_floats
    tri_out, flags_out = out if out is not None else (None, None)
    if floats and tri_out is None:
        tri_out = np.empty((m, floats))
    tri = tri_out[:, :floats] if floats and tri_out is not None else None
    flags = None
    if variant.upload_flags:
        flags = flags_out if flags_out is not None else np.empty(m, dtype=np.uint32)
    args = SetupArgs(
        variant,
        geom,
        lights,
        material,
        frame,
        offset,
        tri,
        flags,
        cache if cache is not None else {},
        on_block,
        scale,
        eye_only,
    )
    return variant.method.setup(args)


# -- planning -----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class DrawPlan:
    """One mesh's draw: the mesh (welded and re-wound where it orients,
    :func:`glshade.geometry.orient.oriented`), its method object and the variant it
    compiles."""

    item: SceneMesh
    variant: Variant

    @property
    def method(self) -> Method:
        """The draw's method object (its variant's)."""
        return self.variant.method

    @property
    def defines(self) -> dict[str, object]:
        return self.variant.defines


@dataclass(frozen=True, eq=False)
class ScenePlan:
    """What a render of a scene will do, before any array or GL object exists.

    Attributes
    ----------
    scene : Scene
    frame : glshade.scene.camera.Frame
        The camera (auto-framed when the scene has none).
    offset : (3,) float64
        The recentring: positions go up as ``(p - offset) / scale``.
    mvp : (4, 4) float64
        View-projection of the recentred, rescaled positions.
    lights : tuple of Light
        Directional first, then point (the shader's order).
    draws : tuple of DrawPlan
    shadows : tuple of ShadowDecision
        Per light (shader order), whether it gets a shadow map and why
        (:mod:`glshade.geometry.shadowing`).
    """

    scene: Scene
    frame: Frame
    offset: np.ndarray
    mvp: np.ndarray
    lights: tuple[Light, ...]
    draws: tuple[DrawPlan, ...]
    shadows: tuple[shadowing.ShadowDecision, ...] = ()

    @property
    def scale(self) -> float:
        """The rescaling: positions go up as ``(p - offset) / scale`` (the scene's radius)."""
        return self.frame.scale


def plan_scene(
    scene: Scene,
    limits: GLLimits | None = None,
    *,
    unnormalized_lee_jen: bool = False,
    variant_overrides: dict | None = None,
) -> ScenePlan:
    """Plan a render: frame, recentring, lights and one :class:`DrawPlan` per mesh.

    Parameters
    ----------
    limits : GLLimits, optional
        The context's limits (``max_vertex_attribs``, ``max_fragment_input_components``);
        None takes Mesa llvmpipe's (16 and 128).
    unnormalized_lee_jen : bool
        ``lee-jen`` without its final normalization (tests).
    variant_overrides : dict, optional
        Force fields of :class:`Variant` (see :func:`choose_variant`).
    """
    scene = with_ground(scene)  # [render] ground = true: one more mesh
    settings = scene.render
    size = settings.size
    bounds = scene.bounds
    frame = camera_mod.resolve(scene.camera, bounds, size, scene.points)
    # recentre and rescale: positions go up as (p - offset) / scale, O(1) at any scale,
    # and the matrix is the camera's in that frame (camera.Frame.normalized)
    offset = frame.centre
    mvp = frame.normalized
    assert mvp is not None, "camera.resolve gives the matrix in the recentred frame"
    lights = ordered_lights(scene.lights)
    method = registry.get_method(settings.method, "render.method")
    items = [orient.oriented(given) for given in scene.meshes]
    shadows = shadow_plan(scene, items, lights, offset, frame.scale)
    maps = [s.map for s in shadows if s.map is not None]
    draws = []
    for item in items:
        assert item.material is not None, "SceneMesh fills a missing material from the file"
        variant = choose_variant(
            settings,
            lights,
            item.material,
            frame,
            limits,
            method.draw_defines(item),
            unnormalized_lee_jen,
            variant_overrides,
            surface=surface.has_surface_color(item.mesh),
            triangles=len(item.mesh.faces),
            method=method,
            uvs=item.mesh.uvs is not None,
        )
        if maps:  # N_SHADOW: only where a map is made
            views = sum(len(m.views) for m in maps)
            variant = replace(variant, n_shadow=len(maps), shadow_views=views)
        draws.append(DrawPlan(item, variant))
    return ScenePlan(scene, frame, offset, mvp, lights, tuple(draws), shadows)


def shadow_plan(
    scene: Scene,
    items: list[SceneMesh],
    lights: tuple[Light, ...],
    offset: np.ndarray,
    scale: float,
) -> tuple[shadowing.ShadowDecision, ...]:
    """Per light (shader order), whether it gets a shadow map (:mod:`.shadowing`)."""
    if not any(li.shadows for li in lights):
        return shadowing.plan_shadows(lights, [], scene.bounds, offset, scale, 0)
    meshes = [(it.mesh.vertices, it.mesh.faces) for it in items]
    size = scene.render.shadow_map_size
    return shadowing.plan_shadows(lights, meshes, scene.bounds, offset, scale, size)


@dataclass(eq=False)
class DrawArrays:
    """One draw's numpy setup, ready to upload.

    Attributes
    ----------
    geom : Geometry
    staging : Staging
        The per-triangle upload arrays (the relights rewrite them in place).
    shade : Shading
        The method's per-triangle data (views into ``staging``) and culling stats.
    corners : (m, 3, k) float32
        Per-corner records (:func:`glshade.gpu.layout.corner_records`), ``parts`` their attributes.
    cache : dict
        What a relight of this draw reuses.
    """

    geom: Geometry
    staging: Staging
    shade: Shading
    corners: np.ndarray
    parts: list
    cache: dict

    @property
    def nbytes(self) -> int:
        """Bytes uploaded: the corner records and the per-triangle arrays."""
        return self.corners.nbytes + self.staging.nbytes


def setup_draw(
    plan: ScenePlan, draw: DrawPlan, *, once: bool = False, alloc: Alloc | None = None
) -> DrawArrays:
    """Everything a draw uploads, in numpy: normals (and keypoints when the method asks),
    the method's per-triangle data written into the float32 upload arrays, and the
    per-corner records; those two formed where ``alloc`` says
    (:data:`~glshade.gpu.layout.Alloc`: in the GL buffers themselves, where the renderer
    maps them).

    ``once``: the draw is never relit nor moved: the keypoint normals (144 bytes a
    triangle) go as soon as the method has read them, before the per-corner records are
    made, unless those take the vertex normals from them.

    A ``controls = "gpu"`` draw of walia-singh (its source: the keypoint normals and
    corners, which no relight or camera move recomputes) takes them into the upload
    records as the geometry forms them, and keeps no float64 keypoint normals."""
    staging = Staging.of(draw.variant, len(draw.item.mesh.faces), alloc)
    assert draw.item.material is not None, "SceneMesh fills a missing material from the file"
    sink = _keypoint_source(draw, staging, plan.lights)
    geom = geometry(draw.item, plan.offset, draw.method.keypoints, plan.scale, sink)
    if once:  # one render of a large mesh: its peak, not the next setup's page faults
        parallel.trim_heap()
    cache: dict = {}
    if sink is not None:  # written as the geometry went: what the method's setup returns
        shade = Shading(staging.views[0], None, {})
    else:
        shade = shading(
            draw.variant,
            geom,
            plan.lights,
            draw.item.material,
            plan.frame,
            plan.offset,
            out=staging.views,
            cache=cache,
            scale=plan.scale,
        )
    if once and not draw.variant.vertex_normals:
        geom = replace(geom, keypoint_rows=None)
    extra_attributes = draw.variant.vertex_color or draw.variant.texcoords
    gv, parts = corner_records(draw.variant, geom, None if extra_attributes else alloc)
    if extra_attributes:  # joined to the records after: a host array
        extra, more = surface.corner_attributes(
            draw.item.mesh, draw.variant.vertex_color, draw.variant.texcoords
        )
        gv, parts = np.concatenate([gv, extra], axis=2), parts + more
    return DrawArrays(geom, staging, shade, gv, parts, cache)


def _keypoint_source(
    draw: DrawPlan, staging: Staging, lights: tuple[Light, ...]
) -> Callable[[slice, np.ndarray, np.ndarray], None] | None:
    """The per-block writer of a draw's GPU-controls source straight from the geometry's
    keypoint blocks (walia-singh with lights, where the corner records need no vertex
    normals from the keypoints), or None."""
    method, variant = draw.method, draw.variant
    if not (
        variant.gpu_controls
        and lights
        and not variant.vertex_normals
        and isinstance(method, walia_singh.WaliaSingh)
    ):
        return None
    tri = staging.views[0]
    assert tri is not None, "the GPU-controls source is at least the six keypoint normals"
    return partial(method.source_block, tri[:, : variant.upload_floats])


def forget_reuse(arrays: DrawArrays) -> None:
    """Drop what only a relight or camera move of an uploaded draw reads: the float64
    geometry (corner rows, keypoint normals: 24 to 72 floats a triangle) and the relight
    cache. A render that draws once (:meth:`glshade.Renderer.render`) keeps the
    triangle count only, so that those arrays are freed before the draw."""
    arrays.geom = Geometry(normals.CornerRows({}, arrays.geom.count), np.empty((0, 3)))
    arrays.cache = {}
