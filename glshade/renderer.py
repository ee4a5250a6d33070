"""GPU side: setup -> buffers -> shader -> image. The only module besides
:mod:`glshade.context` that talks to OpenGL.

One :class:`Renderer` holds one headless context and serves many renders; each render
creates and releases its buffers, so nothing grows per frame (programs, lookup tables and
the last render target are cached).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from . import camera as camera_mod
from . import setup
from .context import GLContext, create_context
from .errors import RenderError
from .scene import REFERENCE, Light, Scene
from .shaders import ProgramCache

PROGRAM = "shade.glsl"
_BARY = np.array([[255, 0, 0, 0], [0, 255, 0, 0], [0, 0, 255, 0]], dtype=np.uint8)
_REFERENCE_KINDS = ("sphere", "torus", "wave")


@dataclass
class RenderResult:
    """One rendered image.

    Attributes
    ----------
    color : (h, w, 4) float32
        Linear RGBA, row 0 the top, alpha 1 on the surface, background elsewhere.
    depth : (h, w) float32
        Window depth in [0, 1] (1 = background); :meth:`linear_depth` gives distances.
    frame : glshade.camera.Frame
        The camera used (auto-framed when the scene had none).
    info : dict
        What was compiled and culled, layout bytes, timings (see :meth:`explain`).
    """

    color: np.ndarray
    depth: np.ndarray
    frame: camera_mod.Frame
    info: dict = field(default_factory=dict)

    @property
    def mask(self) -> np.ndarray:
        """(h, w) bool: pixels the surface covers (depth < 1)."""
        return self.depth < 1.0

    def linear_depth(self) -> np.ndarray:
        """(h, w) float32 eye-space distance along the view axis; inf on the background."""
        n, f = self.frame.near, self.frame.far
        z = self.depth.astype(np.float64)
        if self.frame.camera.orthographic:
            d = n + z * (f - n)
        else:
            ndc = 2.0 * z - 1.0
            d = 2.0 * n * f / (f + n - ndc * (f - n))
        return np.where(self.mask, d, np.inf).astype(np.float32)

    def save(self, path, encoding: str = "srgb") -> None:
        """Write ``.png`` (8-bit, sRGB unless ``encoding="linear"``) or ``.npy`` (float)."""
        from .image import save_image

        save_image(path, self.color, encoding=encoding)

    def _repr_png_(self) -> bytes:
        from .image import png_bytes

        return png_bytes(self.color)

    def explain(self) -> str:
        """What this render compiled in and skipped, as text."""
        from .explain import explain_text

        return explain_text(self.info)


def _set(prog, name: str, value) -> None:
    """Write a uniform if the program kept it (the compiler drops unused ones)."""
    u = prog.get(name, None) if hasattr(prog, "get") else None
    if u is None:
        try:
            u = prog[name]
        except KeyError:
            return
    if isinstance(value, np.ndarray):
        u.write(np.ascontiguousarray(value, dtype=np.float32).tobytes())
    else:
        u.value = value


def _attributes(prog, parts: list[tuple[str, str, int]]) -> tuple[str, list[str]]:
    """A moderngl buffer format over ``(name, fmt, bytes)`` parts, skipping attributes the
    program does not have (replaced by padding)."""
    fmt, names = [], []
    for name, f, nbytes in parts:
        if name and name in prog:
            fmt.append(f)
            names.append(name)
        else:
            fmt.append(f"{nbytes}x")
    return " ".join(fmt), names


class Renderer:
    """A headless OpenGL context and everything cached on it.

    Parameters
    ----------
    backend : {"auto", "egl", "osmesa"}
    context : GLContext, optional
        An existing context to share (then ``backend`` is ignored and it is not released).

    Examples
    --------
    >>> with Renderer() as r:                                     # doctest: +SKIP
    ...     result = r.render(scene)
    ...     result.save("out.png")
    """

    def __init__(self, backend: str = "auto", context: GLContext | None = None) -> None:
        self._owns = context is None
        self.gl = context if context is not None else create_context(backend)
        self.ctx = self.gl.ctx
        self.limits = self.gl.info
        self.programs = ProgramCache(self.ctx)
        self._luts: dict = {}
        self._target = None
        self._target_key = None

    # -- lifetime --------------------------------------------------------------------------
    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def release(self) -> None:
        """Free every GL object this renderer made (and the context if it owns it)."""
        if self.ctx is None:
            return
        self.programs.release()
        for tex in self._luts.values():
            tex.release()
        self._luts.clear()
        self._release_target()
        if self._owns:
            self.gl.release()
        self.ctx = None

    @property
    def backend(self) -> str:
        return self.gl.backend

    # -- checks ----------------------------------------------------------------------------
    def check(self, scene: Scene) -> None:
        """Raise RenderError when the render settings exceed what this context can do."""
        w, h = scene.render.size
        top = self.limits["max_size"]
        if w > top or h > top:
            raise RenderError(
                f"render.size = [{w}, {h}] exceeds this GL's limit of {top} "
                f"pixels per side ({self.limits['renderer']})"
            )
        if scene.render.samples > self.limits["max_samples"]:
            raise RenderError(
                f"render.samples = {scene.render.samples} exceeds this GL's "
                f"limit of {self.limits['max_samples']} MSAA samples"
            )

    # -- targets ---------------------------------------------------------------------------
    def _release_target(self) -> None:
        if self._target is not None:
            for obj in self._target:
                obj.release()
        self._target = None
        self._target_key = None

    def _targets(self, size: tuple[int, int], samples: int):
        key = (size, samples)
        if self._target_key != key:
            self._release_target()
            ctx = self.ctx
            color = ctx.renderbuffer(size, 4, dtype="f4")
            depth = ctx.depth_renderbuffer(size)
            resolve = ctx.framebuffer([color], depth)
            objs = [color, depth, resolve]
            draw = resolve
            if samples > 0:
                mcolor = ctx.renderbuffer(size, 4, samples=samples, dtype="f4")
                mdepth = ctx.depth_renderbuffer(size, samples=samples)
                draw = ctx.framebuffer([mcolor], mdepth)
                objs += [mcolor, mdepth, draw]
            self._target = objs
            self._target_key = key
        return self._target[-1], self._target[2]  # (draw, resolve)

    def _lut(self, shininess: float, n: int):
        key = (float(shininess), int(n))
        tex = self._luts.get(key)
        if tex is None:
            x = np.linspace(0.0, 1.0, n)
            table = (x**shininess).astype(np.float32)
            tex = self.ctx.texture((n, 1), 1, table.tobytes(), dtype="f4")
            tex.filter = (self.ctx.LINEAR, self.ctx.LINEAR)
            tex.repeat_x = tex.repeat_y = False
            self._luts[key] = tex
        return tex

    # -- rendering -------------------------------------------------------------------------
    def render(
        self, scene: Scene, *, explain: bool = False, unnormalized_lee_jen: bool = False
    ) -> RenderResult:
        """Render a scene.

        Parameters
        ----------
        scene : Scene
        explain : bool
            Also count, per pixel, which triangles' work was culled (one extra pass), and
            fill ``result.info`` for :meth:`RenderResult.explain`.
        unnormalized_lee_jen : bool
            ``lee-jen`` without its final normalization (tests: it then equals
            ``walia-singh`` for directional lights and an orthographic camera).
        """
        if self.ctx is None:
            raise RenderError("this Renderer was released")
        self.check(scene)
        t0 = time.perf_counter()
        settings = scene.render
        size = settings.size
        bounds = scene.bounds
        points = scene.points
        offset, _ = camera_mod.bounding_sphere(bounds)
        frame = camera_mod.resolve(scene.camera, bounds, size, points)
        # recentre: positions go up as (p - offset), so the matrix takes T(offset)
        translate = np.eye(4)
        translate[:3, 3] = offset
        mvp = frame.view_projection @ translate
        lights = setup.ordered_lights(scene.lights)
        draws = []
        for item in scene.meshes:
            reference = None
            if settings.method == REFERENCE:
                reference = self._reference_kind(item.mesh)
            variant = setup.choose_variant(
                settings, lights, item.material, frame, self.limits, reference, unnormalized_lee_jen
            )
            geom = setup.geometry(item, offset, settings.method in ("lee-jen", "walia-singh"))
            shade = setup.shading(variant, geom, lights, item.material, frame, offset)
            draws.append((item, variant, geom, shade))
        t_setup = time.perf_counter() - t0

        draw_fbo, resolve_fbo = self._targets(size, settings.samples)
        ctx = self.ctx
        draw_fbo.use()
        ctx.viewport = (0, 0, *size)
        bg = settings.background
        draw_fbo.clear(*bg, depth=1.0)
        self._state(settings.cull)
        info_draws = []
        for item, variant, geom, shade in draws:
            info_draws.append(
                self._draw(item, variant, geom, shade, lights, frame, offset, mvp, settings)
            )
        if draw_fbo is not resolve_fbo:
            ctx.copy_framebuffer(resolve_fbo, draw_fbo)
        color = np.frombuffer(resolve_fbo.read(components=4, dtype="f4"), dtype=np.float32)
        color = color.reshape(size[1], size[0], 4)[::-1].copy()
        raw = resolve_fbo.read(components=1, attachment=-1, dtype="f4")
        depth = np.frombuffer(raw, dtype=np.float32)
        depth = depth.reshape(size[1], size[0])[::-1].copy()
        info = {
            "backend": self.backend,
            "renderer": self.limits["renderer"],
            "method": settings.method,
            "size": list(size),
            "samples": settings.samples,
            "draws": info_draws,
            "setup_seconds": t_setup,
            "total_seconds": time.perf_counter() - t0,
        }
        if explain:
            info["pixels"] = self._explain_pass(draws, lights, frame, offset, mvp, settings)
        return RenderResult(color, depth, frame, info)

    def _state(self, cull: str) -> None:
        ctx = self.ctx
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.BLEND)
        if cull == "back":
            ctx.enable(ctx.CULL_FACE)
            ctx.front_face = "ccw"
            ctx.cull_face = "back"
        else:
            ctx.disable(ctx.CULL_FACE)

    @staticmethod
    def _reference_kind(mesh) -> str:
        kind = mesh.analytic.get("kind") if mesh.analytic else None
        if kind not in _REFERENCE_KINDS:
            raise RenderError(
                f"method 'reference' needs an analytic builtin mesh (sphere, "
                f"icosphere, torus, wave); {mesh.name!r} has no exact surface"
            )
        return kind

    def _uniforms(self, prog, item, variant, lights, frame, offset, mvp) -> None:
        mat = item.material
        _set(prog, "u_mvp", mvp.T)
        _set(prog, "u_color", tuple(mat.color))
        _set(prog, "u_ambient", mat.ambient)
        _set(prog, "u_diffuse", mat.diffuse)
        if lights:
            _set(prog, "u_light_radiance", np.stack([li.radiance for li in lights]))
        dirs = [li.to_light for li in lights if li.type == "directional"]
        points = [np.asarray(li.position) - offset for li in lights if li.type == "point"]
        if dirs:
            _set(prog, "u_light_dir", np.stack(dirs))
        if points:
            _set(prog, "u_light_pos", np.stack(points))
        if variant.specular:
            _set(prog, "u_specular_color", tuple(mat.specular_color))
            _set(prog, "u_specular", mat.specular)
            _set(prog, "u_shininess", mat.shininess)
        _set(prog, "u_eye", tuple(frame.eye - offset))
        _set(prog, "u_view_dir", tuple(-frame.forward))
        if variant.reference:
            a = item.mesh.analytic
            _set(prog, "u_offset", tuple(offset))
            if variant.reference == "sphere":
                _set(prog, "u_ref", (*a["center"], a["radius"]))
            elif variant.reference == "torus":
                axis = np.asarray(a["axis"], dtype=np.float64)
                _set(prog, "u_ref", (*a["center"], a["major"]))
                _set(prog, "u_ref2", (*(axis / np.linalg.norm(axis)), a["minor"]))
            else:
                _set(prog, "u_ref", (a["amplitude"], a["frequency"], 0.0, 0.0))

    def _buffers(self, prog, variant, geom, shade):
        """VBOs/textures of one draw; returns (vao content, objects to release, bytes/tri)."""
        ctx = self.ctx
        m = geom.count
        with_normal = variant.method in ("phong", "gouraud")
        dtype = [("p", "f4", 3), ("b", "u1", 4)] + ([("n", "f4", 3)] if with_normal else [])
        gv = np.empty((m, 3), dtype=dtype)
        gv["p"] = geom.triangles
        gv["b"] = _BARY
        parts = [("in_position", "3f", 12), ("in_bary", "3f1 x", 4)]
        if with_normal:
            gv["n"] = geom.normals
            parts.append(("in_normal", "3f", 12))
        fmt, names = _attributes(prog, parts)
        geo_vbo = ctx.buffer(gv.tobytes())
        content = [(geo_vbo, fmt, *names)] if names else []
        objects = [geo_vbo]
        layout = {"geometry": 3 * gv.dtype.itemsize}
        n4 = variant.tri_vec4s
        if variant.texture:
            tex_objs, nbytes = self._tri_textures(prog, variant, shade)
            objects += tex_objs
            layout["texture"] = nbytes
        elif n4 or variant.uses_flags:
            sd = []
            if n4:
                sd.append(("t", "f4", 4 * n4))
            if variant.uses_flags:
                sd.append(("f", "u4"))
            sv = np.zeros((m, 3), dtype=sd)
            if n4:
                tri = np.zeros((m, 4 * n4), dtype=np.float32)
                tri[:, : shade.tri.shape[1]] = shade.tri
                sv["t"] = tri[:, None, :]
            sparts = [("in_tri", f"{4 * n4}f", 16 * n4)] if n4 else []
            if variant.uses_flags:
                sv["f"] = shade.flags[:, None]
                sparts.append(("in_flags", "u", 4))
            sfmt, snames = _attributes(prog, sparts)
            vbo = ctx.buffer(sv.tobytes())
            objects.append(vbo)
            if snames:
                content.append((vbo, sfmt, *snames))
            layout["shading"] = 3 * sv.dtype.itemsize
        return content, objects, layout

    def _tri_textures(self, prog, variant, shade):
        ctx = self.ctx
        w = variant.texture_width
        m = len(shade.tri)
        n4 = variant.tri_vec4s
        texels = m * n4
        rows = max(1, -(-texels // w))
        data = np.zeros((rows * w, 4), dtype=np.float32)
        flat = np.zeros((m, 4 * n4), dtype=np.float32)
        flat[:, : shade.tri.shape[1]] = shade.tri
        data[:texels] = flat.reshape(-1, 4)
        tex = ctx.texture((w, rows), 4, data.tobytes(), dtype="f4")
        tex.filter = (ctx.NEAREST, ctx.NEAREST)
        objs = [tex]
        tex.use(1)
        _set(prog, "u_tri", 1)
        nbytes = 16 * n4
        if variant.uses_flags:
            frows = max(1, -(-m // w))
            fdata = np.zeros(frows * w, dtype=np.uint32)
            fdata[:m] = shade.flags
            ftex = ctx.texture((w, frows), 1, fdata.tobytes(), dtype="u4")
            ftex.filter = (ctx.NEAREST, ctx.NEAREST)
            ftex.use(2)
            _set(prog, "u_flags", 2)
            objs.append(ftex)
            nbytes += 4
        return objs, nbytes

    def _draw(
        self, item, variant, geom, shade, lights, frame, offset, mvp, settings, extra_defines=None
    ) -> dict:
        defines = dict(variant.defines)
        if extra_defines:
            defines.update(extra_defines)
        prog = self.programs.get(PROGRAM, defines)
        self._uniforms(prog, item, variant, lights, frame, offset, mvp)
        if variant.lut and variant.specular:
            self._lut(item.material.shininess, settings.lut_size).use(0)
            _set(prog, "u_lut", 0)
            _set(prog, "u_lut_size", float(settings.lut_size))
        content, objects, layout = self._buffers(prog, variant, geom, shade)
        try:
            vao = self.ctx.vertex_array(prog, content)
            try:
                vao.render(vertices=3 * geom.count)
            finally:
                vao.release()
        finally:
            for obj in objects:
                obj.release()
        return {
            "mesh": item.mesh.name,
            "triangles": geom.count,
            "effects": variant.effects,
            "defines": defines,
            "bytes_per_triangle": layout,
            "culled_triangles": shade.stats,
        }

    def _explain_pass(self, draws, lights, frame, offset, mvp, settings) -> dict:
        """Per-pixel culling shares: redraw writing each triangle's flags (samples 0)."""
        ctx = self.ctx
        size = settings.size
        tex = ctx.renderbuffer(size, 2, dtype="u4")
        depth = ctx.depth_renderbuffer(size)
        fbo = ctx.framebuffer([tex], depth)
        try:
            fbo.use()
            fbo.clear(0, 0, 0, 0, depth=1.0)
            self._state(settings.cull)
            for item, variant, geom, shade in draws:
                self._draw(
                    item,
                    variant,
                    geom,
                    shade,
                    lights,
                    frame,
                    offset,
                    mvp,
                    settings,
                    {"OUTPUT_FLAGS": True},
                )
            raw = np.frombuffer(fbo.read(components=2, dtype="u4"), dtype=np.uint32)
        finally:
            fbo.release()
            tex.release()
            depth.release()
        raw = raw.reshape(-1, 2)
        covered = raw[:, 1] > 0
        flags = raw[covered, 0]
        n = int(covered.sum())
        out = {"covered": n, "diffuse_culled": [], "highlight_culled": []}
        for i in range(len(lights)):
            for key, bit in (("diffuse_culled", 2 * i), ("highlight_culled", 2 * i + 1)):
                share = float(((flags >> np.uint32(bit)) & 1).mean()) if n else 0.0
                out[key].append(share)
        return out


_default: Renderer | None = None


def default_renderer(backend: str = "auto") -> Renderer:
    """A process-wide renderer, made on first use (nothing is created at import)."""
    global _default
    if (
        _default is None
        or _default.ctx is None
        or (backend != "auto" and _default.backend != backend)
    ):
        if _default is not None:
            _default.release()
        _default = Renderer(backend)
    return _default


def render(scene: Scene, backend: str = "auto", **kwargs) -> RenderResult:
    """Render with the process-wide :func:`default_renderer`."""
    return default_renderer(backend).render(scene, **kwargs)


def relit(scene: Scene, lights: list[Light] | tuple[Light, ...]) -> Scene:
    """The same scene under other lights."""
    return replace(scene, lights=tuple(lights))
