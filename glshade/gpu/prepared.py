"""A prepared scene: what :meth:`Renderer.prepare <glshade.gpu.renderer.Renderer.prepare>`
set up and uploaded, to draw, relight and re-view many times, and the figures of what it
uploaded (:meth:`Prepared.stats`, which the bench reads).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from glshade.errors import RenderError, SceneError
from glshade.geometry import setup
from glshade.gpu.threads import Owner
from glshade.gpu.upload import Draw
from glshade.scene import camera as camera_mod
from glshade.scene.model import Camera, Light, Scene


@dataclass(frozen=True)
class DrawStats:
    """What one draw of a prepared scene uploads and culls (:meth:`Prepared.stats`).

    Attributes
    ----------
    mesh : str
    triangles : int
    effects : list of str
        What the variant compiles in (as ``--explain`` lists it).
    controls : {"numpy", "vertex stage", "per pixel"}
        Where the per-triangle values are formed.
    texture_path : bool
        The per-triangle data go up as textures (too many lights for the attributes).
    draw_calls : int
        Draw calls a frame (texture path: one per chunk of rows; a software rasterizer
        draws a large mesh in several, :data:`~glshade.gpu.upload.SOFTWARE_CALL_TRIANGLES`).
    bytes_per_triangle : dict of str to int
        ``geometry`` and ``shading`` or ``texture`` (as ``info["draws"]``).
    geometry_bytes, staging_bytes : int
        Bytes of the per-corner vertex buffer, and of the per-triangle data (buffer or
        textures; a relight writes them again where they depend on the lights).
    culled : dict
        Shares of triangles culled per light (``diffuse_culled``, ``highlight_culled``).
    """

    mesh: str
    triangles: int
    effects: list[str]
    controls: str
    texture_path: bool
    draw_calls: int
    bytes_per_triangle: dict[str, int]
    geometry_bytes: int
    staging_bytes: int
    culled: dict[str, Any]

    @property
    def upload_bytes(self) -> int:
        """Bytes uploaded: geometry and per-triangle data."""
        return self.geometry_bytes + self.staging_bytes

    @classmethod
    def of(cls, d: Draw) -> DrawStats:
        v = d.variant
        where = "per pixel" if v.per_pixel else "vertex stage" if v.gpu_controls else "numpy"
        return cls(
            mesh=d.item.mesh.name,
            triangles=d.geom.count,
            effects=v.effects,
            controls=where,
            texture_path=bool(v.texture),
            draw_calls=d.calls,
            bytes_per_triangle=dict(d.layout),
            geometry_bytes=d.geometry_bytes,
            staging_bytes=d.staging_bytes,
            culled=dict(d.shade.stats),
        )


@dataclass(frozen=True)
class PreparedStats:
    """What a prepared scene uploaded, summed over its draws (:meth:`Prepared.stats`).

    Attributes
    ----------
    triangles : int
    setup_seconds : float
        Numpy setup and uploads of :meth:`Renderer.prepare`.
    draws : tuple of DrawStats
    """

    triangles: int
    setup_seconds: float
    draws: tuple[DrawStats, ...]

    @property
    def upload_bytes(self) -> int:
        """Bytes uploaded by every draw."""
        return sum(d.upload_bytes for d in self.draws)

    @property
    def upload_bytes_per_triangle(self) -> float:
        return self.upload_bytes / max(1, self.triangles)


@dataclass(eq=False)
class Prepared:
    """A scene set up and uploaded: draw it, relight it, move its camera, read it, release
    it (:meth:`Renderer.prepare` makes it).

    Attributes
    ----------
    scene : Scene
        The scene as last set (:meth:`Renderer.set_camera` replaces its camera).
    frame : glshade.scene.camera.Frame
        The camera, auto-framed when the scene had none.
    offset : (3,) float64
        The recentring: positions went up as ``(p - offset) / frame.scale``.
    mvp : (4, 4) float64
        View-projection of the recentred positions.
    lights : tuple of Light
        Directional first, then point (the shader's order).
    draws : list of Draw
        One per mesh; empty once released.
    setup_seconds : float
    outputs : tuple of str
        The outputs compiled in (:data:`glshade.gpu.outputs.OUTPUTS`).
    normal_space : {"world", "camera"}

    Examples
    --------
    >>> with r.prepare(scene) as p:                              # doctest: +SKIP
    ...     print(p, p.stats().upload_bytes_per_triangle)
    ...     r.draw(p)
    ...     image = r.read(p).color
    """

    scene: Scene
    frame: camera_mod.Frame
    offset: np.ndarray
    mvp: np.ndarray
    lights: tuple
    draws: list[Draw]
    setup_seconds: float
    ctx: Any = None  # the moderngl context the draws live in
    plan: setup.ScenePlan | None = None  # what glshade.geometry.setup.plan_scene decided
    framing: tuple | None = None  # (bounds, farthest point): what set_camera frames with
    owner: Owner | None = None  # the thread of the Renderer that made it
    outputs: tuple[str, ...] = ("color",)
    normal_space: str = "world"
    shadows: Any = None  # glshade.gpu.shadows.ShadowMaps where a light has a map

    @classmethod
    def of_plan(
        cls,
        plan: setup.ScenePlan,
        ctx: Any,
        owner: Owner,
        outputs: tuple[str, ...],
        normal_space: str,
    ) -> Prepared:
        """A prepared scene of ``plan`` with no draws yet."""
        return cls(
            plan.scene,
            plan.frame,
            plan.offset,
            plan.mvp,
            plan.lights,
            [],
            0.0,
            ctx,
            plan,
            owner=owner,
            outputs=outputs,
            normal_space=normal_space,
        )

    @property
    def triangles(self) -> int:
        """Triangles over every draw."""
        return sum(d.geom.count for d in self.draws)

    def stats(self) -> PreparedStats:
        """What was uploaded and culled, draw by draw.

        Returns
        -------
        PreparedStats
            Triangles, setup time and per draw a :class:`DrawStats` (bytes per triangle,
            the staging arrays' size, culled shares, where the values are formed).
        """
        draws = tuple(DrawStats.of(d) for d in self.draws)
        return PreparedStats(self.triangles, self.setup_seconds, draws)

    def _frame_for(self, camera: Camera | None) -> camera_mod.Frame:
        """The frame ``camera`` gives this scene, in the recentring the positions went up
        in (whatever this camera's own would be); a RenderError if the projection kind
        differs from the prepared one (the programs differ)."""
        if self.framing is None:  # the framing depends on the points only by their
            bounds, points = self.scene.bounds, self.scene.points  # farthest from the centre
            centre, _ = camera_mod.bounding_sphere(bounds)
            d = points - centre
            far = points[[int(np.einsum("ij,ij->i", d, d).argmax())]]
            self.framing = (bounds, far)
        bounds, far = self.framing
        frame = camera_mod.resolve(camera, bounds, self.scene.render.size, far, normalized=False)
        if frame.camera.orthographic != self.frame.camera.orthographic:
            raise RenderError(
                "set_camera keeps the projection (perspective or orthographic); prepare the "
                "scene again to change it"
            )
        centre, scale = self.frame.centre, self.frame.scale
        mvp = frame.normalized_in(centre, scale)
        return replace(frame, centre=centre, scale=scale, normalized=mvp)

    def __repr__(self) -> str:
        """One line: method, size, triangles, draws, lights, setup time (no arrays)."""
        settings = self.scene.render
        w, h = settings.size
        n = len(self.draws)
        state = f"{self.triangles} triangles in {n} draw{'s' * (n != 1)}" if n else "released"
        lights = f"{len(self.lights)} light{'s' * (len(self.lights) != 1)}"
        return (
            f"Prepared(method={settings.method!r}, {w}x{h}, {state}, {lights}, "
            f"setup {1e3 * self.setup_seconds:.1f} ms)"
        )

    def release(self) -> None:
        """Release the draws' GL objects (safe to call twice, and after the renderer).

        Raises
        ------
        RenderError
            Called from a thread other than its renderer's.
        """
        if not self.draws:
            return
        if self.ctx is None or _released(self.ctx):
            self.draws, self.shadows = [], None  # the GL objects went with their context
            return
        if self.owner is not None:
            self.owner.check("a prepared scene (like its Renderer)")
        self.ctx.__enter__()  # another Renderer may have taken the thread since
        for d in self.draws:
            d.release()
        self.draws = []
        if self.shadows is not None:
            self.shadows.release()
            self.shadows = None

    def __enter__(self) -> Prepared:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def expect(where: str, value: object, kind: type | tuple[type, ...], what: str) -> None:
    """A SceneError at the public call when ``value`` is not a ``kind``."""
    if not isinstance(value, kind):
        raise SceneError(f"{where} must be {what}, not {type(value).__name__}")


def light_list(lights: object) -> tuple[Light, ...]:
    """``lights`` as a tuple of Light, else a SceneError naming what it got."""
    if isinstance(lights, (str, bytes, Light)) or not isinstance(lights, Iterable):
        raise SceneError(f"lights must be a list of glshade.Light, not {type(lights).__name__}")
    out = tuple(lights)
    for li in out:
        expect("lights", li, Light, "a list of glshade.Light")
    return out


def _released(ctx: Any) -> bool:
    """Whether a moderngl context was released (its objects then are gone too)."""
    return type(getattr(ctx, "mglo", None)).__name__ == "InvalidObject"
