"""GPU side: setup -> buffers -> shader -> image. The only module besides
:mod:`glshade.gpu.context` that talks to OpenGL.

One :class:`Renderer` holds one headless context and serves many renders; each render
creates and releases its buffers, so nothing grows per frame (programs, lookup tables and
the last render target are cached).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from glshade.errors import RenderError, SceneError
from glshade.geometry import setup
from glshade.gpu import layout
from glshade.gpu import limits as gl_limits
from glshade.gpu import outputs as outputs_mod
from glshade.gpu import readback as readback_mod
from glshade.gpu.context import GLContext, create_context
from glshade.gpu.readback import Encoder8, check_color_read
from glshade.gpu.shaders import ProgramCache
from glshade.gpu.textures import base_color_texture
from glshade.gpu.threads import Owner, PerThread
from glshade.methods.base import Shading
from glshade.methods.variant import Variant, ordered_lights
from glshade.scene import camera as camera_mod
from glshade.scene import spot
from glshade.scene.model import Camera, Light, Scene

PROGRAM = "shade.glsl"


@dataclass
class RenderResult:
    """One rendered image.

    Attributes
    ----------
    color : (h, w, 4) float32, or None
        Linear RGBA, row 0 the top, alpha 1 on the surface, background elsewhere. None
        when the colour was read back as 8 bits only (``Renderer.read(color="srgb8")``).
    depth : (h, w) float32
        Window depth in [0, 1] (1 = background); :meth:`linear_depth` gives distances.
    frame : glshade.scene.camera.Frame
        The camera used (auto-framed when the scene had none).
    info : dict
        What was compiled and culled, layout bytes, timings (see :meth:`explain`);
        ``info["readback"]`` is how the colour was read (``"float"``, ``"srgb8"``,
        ``"linear8"``).
    color8 : (h, w, 4) uint8, or None
        The colour encoded to 8 bits on the GPU (sRGB colour channels for ``"srgb8"``,
        linear for ``"linear8"``; alpha linear), row 0 the top, contiguous: the bytes
        :func:`~glshade.imaging.image.to_uint8` gives of the float colour. None after a
        float read.
    """

    color: np.ndarray | None
    depth: np.ndarray
    frame: camera_mod.Frame
    info: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)  # name -> array (glshade.gpu.outputs)
    color8: np.ndarray | None = None
    color8_encoding: str | None = None  # "srgb" or "linear": how color8 was encoded

    def output(self, name: str) -> np.ndarray:
        """One output by name (:data:`glshade.gpu.outputs.OUTPUTS`): ``color`` always,
        the others when the scene was prepared with them."""
        if name == "color":
            if self.color is None:
                raise RenderError(
                    f"the float colour was not read back (read as {self.color8_encoding} "
                    "8-bit only); read with color='float'"
                )
            return self.color
        if name not in self.outputs:
            raise RenderError(
                f"output {name!r} was not rendered; ask for it (outputs=...); "
                f"rendered: {', '.join(['color', *self.outputs])}"
            )
        return self.outputs[name]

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
        from glshade.imaging.outputs_io import save_color

        save_color(path, self, encoding=encoding)

    def _repr_png_(self) -> bytes:
        from glshade.imaging.image import png_bytes

        if self.color is None and self.color8_encoding == "srgb":
            return png_bytes(self.color8, encoded=True)
        return png_bytes(self.output("color"))

    def __repr__(self) -> str:
        """One line: size, method, samples, backend and covered pixels (no arrays)."""
        h, w = self.depth.shape[:2]
        parts = [f"{w}x{h}"]
        parts += [
            f"{k}={self.info[k]!r}" for k in ("method", "samples", "backend") if k in self.info
        ]
        parts.append(f"covered={int(np.count_nonzero(self.depth < 1.0))}/{w * h} px")
        return f"RenderResult({', '.join(parts)})"

    def explain(self) -> str:
        """What this render compiled in and skipped, as text."""
        from glshade.tools.explain import explain_text

        return explain_text(self.info)


def _set(prog, name: str, value) -> None:
    """Write a uniform if the program kept it (the compiler drops unused ones)."""
    u = prog.get(name, None)
    if u is None:
        return
    if isinstance(value, np.ndarray):  # float64 maths: refused if beyond float32
        u.write(np.ascontiguousarray(gl_limits.float32_uniform(name, value)).tobytes())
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


def _content(prog, buffers) -> list:
    """vertex_array content for a program over (vbo, parts) buffers."""
    content = []
    for vbo, parts in buffers:
        fmt, names = _attributes(prog, parts)
        if names:
            content.append((vbo, fmt, *names))
    return content


#: GL_FIRST_VERTEX_CONVENTION (core since OpenGL 3.2)
_FIRST_VERTEX_CONVENTION = 0x8E4D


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
        self._owner = Owner()
        self.gl = context if context is not None else create_context(backend)
        self.ctx = self.gl.ctx
        self.limits = self.gl.limits
        self.programs = ProgramCache(self.ctx)
        self._luts: dict = {}
        self._target = None
        self._target_key = None
        self._readback = Encoder8(self.ctx, self.limits)

    # -- lifetime --------------------------------------------------------------------------
    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def release(self) -> None:
        """Free every GL object this renderer made (and the context if it owns it)."""
        if self.ctx is None:
            return
        self._use()
        self.programs.release()
        for tex in self._luts.values():
            tex.release()
        self._luts.clear()
        self._release_target()
        self._readback.release()
        if self._owns:
            self.gl.release()
        self.ctx = None

    @property
    def backend(self) -> str:
        return self.gl.backend

    def _use(self) -> None:
        """Make this renderer's context current on the calling thread: a second Renderer
        made in the same thread takes the thread over, and GL calls (and releases) would
        otherwise go to its context. A released renderer, or a call from a thread other
        than its creator's (see :mod:`glshade.gpu.threads`), is a RenderError."""
        if self.ctx is None:
            raise RenderError("this Renderer was released; make a new one")
        self._owner.check()
        self.ctx.__enter__()

    # -- checks ----------------------------------------------------------------------------
    def check(self, scene: Scene) -> None:
        """Raise RenderError when the render settings exceed what this context can do."""
        gl_limits.check_target(self.limits, scene.render.size, scene.render.samples)
        gl_limits.check_lut(self.limits, scene.render)

    # -- targets ---------------------------------------------------------------------------
    def _release_target(self) -> None:
        if self._target is not None:
            # Bind the default framebuffer first: moderngl re-binds the last used
            # framebuffer after creating one, and re-binding a deleted name is
            # GL_INVALID_OPERATION (every render that changed size or samples left it).
            self.ctx.detect_framebuffer(0).use()
            for obj in self._target:
                obj.release()
        self._target = None
        self._target_key = None

    def _targets(self, size: tuple[int, int], samples: int, extra: tuple[str, ...] = ()):
        """(draw, resolve) framebuffers: colour, then the ``extra`` output targets
        (:mod:`glshade.gpu.outputs`), and the depth buffer. The resolved colour is a
        texture (its first object), which the 8-bit read-back samples."""
        key = (size, samples, tuple(extra))
        if self._target_key != key:
            self._release_target()
            ctx = self.ctx
            objs: list = []

            def colours(n_samples: int) -> list:
                if n_samples == 0:  # the resolved colour: a texture the 8-bit pass reads
                    tex = ctx.texture(size, 4, dtype="f4")
                    tex.filter = (ctx.NEAREST, ctx.NEAREST)
                    out = [tex]
                else:
                    out = [ctx.renderbuffer(size, 4, samples=n_samples, dtype="f4")]
                for name in extra:
                    comps, dtype = outputs_mod.FORMATS[name]
                    out.append(ctx.renderbuffer(size, comps, samples=n_samples, dtype=dtype))
                return out

            try:
                with gl_limits.refused(gl_limits.describe_target(size, samples), self.limits):
                    cols = colours(0)
                    objs += [*cols, ctx.depth_renderbuffer(size)]
                    objs.append(ctx.framebuffer(cols, objs[len(cols)]))
                    self._resolve_index = len(objs) - 1
                    if samples > 0:
                        mcols = colours(samples)
                        objs += [*mcols, ctx.depth_renderbuffer(size, samples=samples)]
                        objs.append(ctx.framebuffer(mcols, objs[-1]))
            except RenderError:
                ctx.detect_framebuffer(0).use()
                for obj in objs:
                    obj.release()
                raise
            self._target = objs
            self._target_key = key
        return self._target[-1], self._target[self._resolve_index]  # (draw, resolve)

    def _lut(self, shininess: float, n: int):
        key = (float(shininess), int(n))
        tex = self._luts.get(key)
        if tex is None:
            x = np.linspace(0.0, 1.0, n)
            table = (x**shininess).astype(np.float32)
            with gl_limits.refused(f"a {n}-texel specular lookup texture", self.limits):
                tex = self.ctx.texture((n, 1), 1, table.tobytes(), dtype="f4")
            tex.filter = (self.ctx.LINEAR, self.ctx.LINEAR)
            tex.repeat_x = tex.repeat_y = False
            self._luts[key] = tex
        return tex

    # -- rendering -------------------------------------------------------------------------
    def render(
        self,
        scene: Scene,
        *,
        explain: bool = False,
        unnormalized_lee_jen: bool = False,
        variant_overrides: dict | None = None,
        outputs: str | tuple[str, ...] | None = None,
        normal_space: str = "world",
        color: str = "float",
    ) -> RenderResult:
        """Render a scene: :meth:`prepare`, :meth:`draw`, :meth:`read`, release.

        Parameters
        ----------
        scene : Scene
        explain : bool
            Also count, per pixel, which triangles' work was culled (one extra pass), and
            fill ``result.info`` for :meth:`RenderResult.explain`.
        unnormalized_lee_jen : bool
            ``lee-jen`` without its final normalization (tests: it then equals
            ``walia-singh`` for directional lights and an orthographic camera).
        variant_overrides : dict, optional
            Force fields of :class:`~glshade.methods.variant.Variant` (e.g. ``{"specular": True}``
            to compile the specular path into a matte scene); for tests and the bench.
        outputs, normal_space
            See :meth:`prepare`; the arrays are in ``result.outputs``.
        color : {"float", "srgb8", "linear8"}
            How the colour is read back; see :meth:`read`.
        """
        check_color_read(color)
        t0 = time.perf_counter()
        prepared = self.prepare(
            scene,
            unnormalized_lee_jen=unnormalized_lee_jen,
            variant_overrides=variant_overrides,
            outputs=outputs,
            normal_space=normal_space,
        )
        try:
            self.draw(prepared)
            result = self.read(prepared, color=color)
            if explain:
                result.info["pixels"] = self._explain_pass(prepared)
        finally:
            prepared.release()
        result.info["total_seconds"] = time.perf_counter() - t0
        return result

    def prepare(
        self,
        scene: Scene,
        *,
        unnormalized_lee_jen: bool = False,
        variant_overrides: dict | None = None,
        outputs: str | tuple[str, ...] | None = None,
        normal_space: str = "world",
    ) -> Prepared:
        """Numpy setup, programs and uploads of a scene, ready to :meth:`draw` many times.

        ``outputs`` (names of :data:`glshade.gpu.outputs.OUTPUTS`, default colour only)
        are compiled into the same pass as extra render targets; ``normal_space`` is
        ``"world"`` or ``"camera"`` (the camera's axes, OpenGL convention). The caller
        releases the result (``with renderer.prepare(scene) as p: ...``).
        """
        _expect("scene", scene, Scene, "a glshade.Scene (glshade.load_scene reads a file)")
        outputs = outputs_mod.parse_outputs(outputs)
        if normal_space not in outputs_mod.NORMAL_SPACES:
            raise RenderError(
                f"normal_space = {normal_space!r}; use one of: "
                + ", ".join(outputs_mod.NORMAL_SPACES)
            )
        self._use()
        self.check(scene)
        t0 = time.perf_counter()
        plan = setup.plan_scene(
            scene,
            self.limits,
            unnormalized_lee_jen=unnormalized_lee_jen,
            variant_overrides=variant_overrides,
        )
        prepared = Prepared(
            scene, plan.frame, plan.offset, plan.mvp, plan.lights, [], 0.0, self.ctx, plan
        )
        prepared.owner = self._owner
        prepared.outputs, prepared.normal_space = outputs, normal_space
        try:
            for index, draw in enumerate(plan.draws):
                defines = {**draw.defines, **outputs_mod.defines(outputs, draw.method.normal)}
                prog = self.programs.get(PROGRAM, defines)  # compile errors first
                arrays = setup.setup_draw(plan, draw)
                d = self._upload(draw, prog, arrays, plan.offset, plan.scale)
                d.defines, d.index = defines, index
                prepared.draws.append(d)
        except BaseException:
            prepared.release()
            raise
        prepared.setup_seconds = time.perf_counter() - t0
        return prepared

    def relight(self, prepared: Prepared, lights) -> None:
        """New light directions/positions/colours for a prepared scene: control values
        recomputed and re-uploaded, geometry untouched. The number and types of lights
        must stay the same (else :meth:`prepare` again)."""
        _expect("prepared", prepared, Prepared, "what Renderer.prepare returned")
        lights = _light_list(lights)
        self._use()
        lights = ordered_lights(tuple(lights))
        old = prepared.lights
        if [li.type for li in lights] != [li.type for li in old]:
            raise RenderError(
                "relight keeps the number and types of lights; prepare the "
                "scene again to change them"
            )
        prepared.lights = lights
        for d in prepared.draws:
            if not d.method.depends_on_lights(d.variant):
                continue  # nothing per triangle depends on the lights: uniforms only
            upload = _block_writer(d)
            d.shade = setup.shading(
                d.variant,
                d.geom,
                lights,
                d.item.material,
                prepared.frame,
                prepared.offset,
                out=d.staging.views,
                cache=d.cache,
                on_block=upload,
                scale=prepared.frame.scale,
            )
            if upload is None:
                _write_staging(d)

    def set_camera(self, prepared: Prepared, camera, lights=None) -> None:
        """Move the camera of a prepared scene without setting it up again.

        ``lights`` (optional) replaces the lights in the same pass, as :meth:`relight`
        would (same number and types), for views whose lights move with the camera.

        The geometry, normals and programs stay; the matrices are uniforms. Per-triangle
        data are recomputed only where they depend on the eye: ``walia-singh`` with a
        specular term: its specular control values are cosines with the per-keypoint half
        vectors, which follow the viewer (with a perspective camera through per-keypoint
        eye terms). Those draws (:meth:`~glshade.methods.Method.depends_on_eye`) recompute
        only those: the diffuse values and their culling bits stay as they were
        (``SetupArgs.eye_only``). With ``render.controls = "gpu"`` the shader forms them
        from the uniforms, so every draw is uniforms only. The image equals :meth:`render`
        of the scene with this camera, bit for bit.

        Raises
        ------
        RenderError
            The projection kind changes (perspective <-> orthographic: the programs
            differ) — :meth:`prepare` the scene again.
        """
        from dataclasses import replace

        _expect("prepared", prepared, Prepared, "what Renderer.prepare returned")
        _expect("camera", camera, (Camera, type(None)), "a glshade.Camera or None")
        if lights is not None:
            lights = _light_list(lights)
        self._use()
        scene = replace(prepared.scene, camera=camera)
        if prepared.framing is None:  # the framing depends on the points only by their
            bounds, points = scene.bounds, scene.points  # farthest one from the centre
            centre, _ = camera_mod.bounding_sphere(bounds)
            d = points - centre
            far = points[[int(np.einsum("ij,ij->i", d, d).argmax())]]
            prepared.framing = (bounds, far)
        frame = camera_mod.resolve(
            camera, *prepared.framing[:1], scene.render.size, prepared.framing[1]
        )
        if frame.camera.orthographic != prepared.frame.camera.orthographic:
            raise RenderError(
                "set_camera keeps the projection (perspective or orthographic); prepare the "
                "scene again to change it"
            )
        if lights is not None:
            lights = ordered_lights(tuple(lights))
            if [li.type for li in lights] != [li.type for li in prepared.lights]:
                raise RenderError(
                    "set_camera(lights=...) keeps the number and types of lights; prepare "
                    "the scene again to change them"
                )
        # the setup's frame (positions went up in it), whatever this camera's own would be
        centre, scale = prepared.frame.centre, prepared.frame.scale
        mvp = frame.normalized_in(centre, scale)
        frame = replace(frame, centre=centre, scale=scale, normalized=mvp)
        prepared.scene, prepared.frame, prepared.mvp = scene, frame, mvp
        if lights is not None:
            prepared.lights = lights
            prepared.scene = replace(scene, lights=tuple(lights))
        for d in prepared.draws:
            relit = lights is not None and d.method.depends_on_lights(d.variant)
            if not (relit or d.method.depends_on_eye(d.variant)):
                continue  # nothing per triangle depends on the eye: uniforms only
            upload = _block_writer(d)
            d.shade = setup.shading(
                d.variant,
                d.geom,
                prepared.lights,
                d.item.material,
                frame,
                prepared.offset,
                out=d.staging.views,
                cache=d.cache,
                on_block=upload,
                scale=frame.scale,
                eye_only=not relit,
            )
            if upload is None:
                _write_staging(d)

    def draw(self, prepared: Prepared, frames: int = 1, finish: bool = True) -> None:
        """Clear and draw the prepared scene ``frames`` times into the render target."""
        _expect("prepared", prepared, Prepared, "what Renderer.prepare returned")
        self._use()
        settings = prepared.scene.render
        extra = outputs_mod.targets(prepared.outputs)
        draw_fbo, resolve_fbo = self._targets(settings.size, settings.samples, extra)
        ctx = self.ctx
        draw_fbo.use()
        ctx.viewport = (0, 0, *settings.size)
        self._state(settings.cull)
        for _ in range(frames):
            draw_fbo.clear(*settings.background, depth=1.0)
            for d in prepared.draws:
                self._bind(d, prepared)
                _render(d, d.vao, d.prog)
        if draw_fbo is not resolve_fbo:
            ctx.copy_framebuffer(resolve_fbo, draw_fbo)
        if finish:
            ctx.finish()

    def read(self, prepared: Prepared, color: str = "float") -> RenderResult:
        """The last :meth:`draw` as a :class:`RenderResult`: colour, window depth and the
        outputs the scene was prepared with, each read straight into its array and
        flipped to row 0 on top as a view (no second full-image copy).

        ``color="float"`` reads the linear float RGBA (``result.color``); ``"srgb8"`` or
        ``"linear8"`` instead encodes it to 8 bits on the GPU and reads those
        (``result.color8``, a quarter of the bytes; ``result.color`` is None), equal to
        :func:`~glshade.imaging.image.to_uint8` of the float read
        (:mod:`glshade.gpu.readback`). The draw is untouched: it can be read both ways.
        """
        _expect("prepared", prepared, Prepared, "what Renderer.prepare returned")
        check_color_read(color)
        self._use()
        settings = prepared.scene.render
        size = settings.size
        w, h = size
        extra = outputs_mod.targets(prepared.outputs)
        _, resolve_fbo = self._targets(size, settings.samples, extra)
        color8 = None
        if color == "float":
            colour = np.empty((h, w, 4), dtype=np.float32)
            resolve_fbo.read_into(colour, components=4, dtype="f4")
            colour = colour[::-1]
        else:
            colour = None
            color8 = self._readback.encode(self._target[0], size, color)
        depth = np.empty((h, w), dtype=np.float32)
        resolve_fbo.read_into(depth, components=1, attachment=-1, dtype="f4")
        depth = depth[::-1]
        mask = depth < 1.0
        out: dict = {}
        for i, name in enumerate(extra):
            comps, dtype = outputs_mod.FORMATS[name]
            raw = np.empty((h, w, comps) if comps > 1 else (h, w), dtype=np.dtype(dtype))
            resolve_fbo.read_into(raw, components=comps, attachment=i + 1, dtype=dtype)
            out[name] = outputs_mod.decode(name, raw[::-1], mask)
        if "mask" in prepared.outputs:
            out["mask"] = mask
        info = {
            "backend": self.backend,
            "renderer": self.limits.renderer,
            "method": settings.method,
            "size": list(size),
            "samples": settings.samples,
            "draws": [d.describe() for d in prepared.draws],
            "setup_seconds": prepared.setup_seconds,
            "outputs": list(prepared.outputs),
            "normal_space": prepared.normal_space,
            "readback": color,
        }
        result = RenderResult(colour, depth, prepared.frame, info, out, color8)
        if color8 is not None:
            result.color8_encoding = readback_mod.ENCODING[color]
        return result

    def _state(self, cull: str) -> None:
        ctx = self.ctx
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.BLEND)
        # flat per-triangle values come from each triangle's first vertex (see layout.Staging)
        ctx.provoking_vertex = _FIRST_VERTEX_CONVENTION
        if cull == "back":
            ctx.enable(ctx.CULL_FACE)
            ctx.front_face = "ccw"
            ctx.cull_face = "back"
        else:
            ctx.disable(ctx.CULL_FACE)

    def _bind(self, d: Draw, prepared: Prepared, extra: dict | None = None) -> None:
        """Uniforms and textures of one draw (cheap: set before each frame's draw)."""
        prog = d.prog if extra is None else self.programs.get(PROGRAM, {**d.defines, **extra})
        item, variant, lights = d.item, d.variant, prepared.lights
        offset, frame = prepared.offset, prepared.frame
        # positions in the shader's frame (p - offset) / scale; a point light or eye that
        # far is moved in along its own direction to 1e18 scene radii (see gl_limits)
        to_frame = gl_limits.in_frame(offset, frame.scale)
        mat = item.material
        _set(prog, "u_mvp", prepared.mvp.T)
        _set(prog, "u_color", tuple(mat.color))
        _set(prog, "u_ambient", mat.ambient)
        _set(prog, "u_diffuse", mat.diffuse)
        if lights:
            _set(prog, "u_light_radiance", np.stack([li.radiance for li in lights]))
        dirs = [li.to_light for li in lights if li.type == "directional"]
        points = [to_frame(li.position) for li in lights if li.type == "point"]
        if dirs:
            _set(prog, "u_light_dir", np.stack(dirs))
        if points:
            _set(prog, "u_light_pos", np.stack(points))
        for name, value in spot.uniforms(lights, to_frame, frame.scale).items():
            _set(prog, name, value)
        if variant.specular:
            _set(prog, "u_specular_color", tuple(mat.specular_color))
            _set(prog, "u_specular", mat.specular)
            _set(prog, "u_shininess", mat.shininess)
            if variant.lut:
                self._lut(mat.shininess, prepared.scene.render.lut_size).use(0)
                _set(prog, "u_lut", 0)
                _set(prog, "u_lut_size", float(prepared.scene.render.lut_size))
        _set(prog, "u_eye", to_frame(frame.eye))
        _set(prog, "u_view_dir", tuple(-frame.forward))
        if variant.texture:  # units 1 and 2; :func:`_render` binds each chunk's textures
            _set(prog, "u_tri", 1)
            _set(prog, "u_flags", 2)
        if d.base_texture is not None:
            d.base_texture.use(3)
            _set(prog, "u_base_color", 3)
        for name, value in d.uniforms.items():
            _set(prog, name, value)
        for name, value in d.method.light_uniforms(variant, lights, mat).items():
            _set(prog, name, value)
        if prepared.outputs != ("color",):
            extra_u = outputs_mod.uniforms(frame, offset, d.index, prepared.normal_space)
            for name, value in extra_u.items():
                _set(prog, name, value)

    def _upload(
        self,
        draw: setup.DrawPlan,
        prog,
        arrays: setup.DrawArrays,
        offset: np.ndarray,
        scale: float = 1.0,
    ) -> Draw:
        """VBOs (or textures) and VAO of one mesh's draw."""
        ctx = self.ctx
        variant, geom, staging = draw.variant, arrays.geom, arrays.staging
        d = Draw(draw.item, variant, geom, arrays.shade, prog, variant.defines, staging=staging)
        d.method = draw.method
        d.cache = arrays.cache
        try:
            d.uniforms = draw.method.uniforms(draw.item, offset, scale)
            gv = arrays.corners
            name = draw.item.mesh.name
            hint = "render fewer triangles (or fewer lights) at a time"
            what = f"the {gv.nbytes / 2**20:.0f} MiB vertex buffer of {name!r}"
            with gl_limits.refused(what, self.limits, hint):
                d.geometry_vbo = ctx.buffer(gv)
            d.layout["geometry"] = gv.nbytes // max(1, geom.count)
            d.buffers = [(d.geometry_vbo, arrays.parts)]
            if variant.texture:
                d.chunks = _textures(staging, ctx, self.limits)
                d.textures = [tex for _, _, texs in d.chunks for tex in texs]
                d.layout["texture"] = staging.bytes_per_triangle
            elif staging.records is not None:
                mib = staging.records.nbytes / 2**20
                what = f"the {mib:.0f} MiB per-triangle buffer of {name!r}"
                with gl_limits.refused(what, self.limits, hint):
                    d.shading_vbo = ctx.buffer(staging.records)
                d.layout["shading"] = staging.bytes_per_triangle
            if variant.base_texture:
                d.base_texture = base_color_texture(ctx, draw.item.mesh, self.limits)
            d.vao = self._vertex_array(prog, d)
        except BaseException:  # nothing made so far outlives a failed upload
            d.release()
            raise
        return d

    def _vertex_array(self, prog, d: Draw):
        """The VAO of a draw for ``prog``: per-corner geometry, and the per-triangle
        records read at the first (provoking) vertex of each triangle (see
        :class:`~glshade.gpu.layout.Staging`)."""
        vao = self.ctx.vertex_array(prog, _content(prog, d.buffers))
        st = d.staging
        if d.shading_vbo is None:
            return vao
        stride = st.vertex_stride
        if st.vec4s and st.attribute in prog:
            loc = prog[st.attribute].location
            for k in range(st.vec4s):
                vao.bind(loc + k, "f", d.shading_vbo, "4f", offset=16 * k, stride=stride)
        if st.flags_word is not None and "in_flags" in prog:
            loc = prog["in_flags"].location
            vao.bind(loc, "i", d.shading_vbo, "1u", offset=4 * st.flags_word, stride=stride)
        return vao

    def _explain_pass(self, prepared: Prepared) -> dict:
        """Per-pixel culling shares: redraw writing each triangle's flags (samples 0)."""
        ctx = self.ctx
        settings = prepared.scene.render
        size = settings.size
        objs: list = []
        try:
            with gl_limits.refused(f"a {size[0]}x{size[1]} RG32UI target (--explain)"):
                objs += [ctx.renderbuffer(size, 2, dtype="u4"), ctx.depth_renderbuffer(size)]
                objs.append(ctx.framebuffer(objs[:1], objs[1]))
        except RenderError:
            ctx.detect_framebuffer(0).use()
            for obj in objs:
                obj.release()
            raise
        tex, depth, fbo = objs
        extra = {"OUTPUT_FLAGS": True}
        try:
            fbo.use()
            ctx.viewport = (0, 0, *size)
            fbo.clear(0, 0, 0, 0, depth=1.0)
            self._state(settings.cull)
            for d in prepared.draws:
                prog = self.programs.get(PROGRAM, {**d.defines, **extra})
                self._bind(d, prepared, extra)
                vao = self._vertex_array(prog, d)
                try:
                    _render(d, vao, prog)
                finally:
                    vao.release()
            raw = np.frombuffer(fbo.read(components=2, dtype="u4"), dtype=np.uint32)
        finally:
            fbo.release()
            tex.release()
            depth.release()
        raw = raw.reshape(-1, 2)
        covered = raw[:, 1] > 0
        flags = raw[covered, 0]
        n = int(covered.sum())
        out: dict = {"covered": n}
        kinds = [
            ("diffuse_culled", 0, any(d.variant.diffuse_cull for d in prepared.draws)),
            ("highlight_culled", 1, any(d.variant.highlight_cull for d in prepared.draws)),
        ]
        for key, bit, compiled in kinds:
            if compiled:  # only report the culling some draw compiled in
                bits = 2 * np.arange(len(prepared.lights), dtype=np.uint32) + np.uint32(bit)
                shares = ((flags[:, None] >> bits) & 1).mean(axis=0) if n else 0.0 * bits
                out[key] = [float(x) for x in shares]
        return out


def _chunk_data(staging: layout.Staging, a: int, b: int) -> tuple:
    """The texels (and flag texels) of triangles [a, b), padded to whole rows."""
    w, n4 = staging.width, staging.vec4s
    texels = _rows(staging.texels[a * n4 : b * n4], w)
    flags = None if staging.flag_texels is None else _rows(staging.flag_texels[a:b], w)
    return texels, flags


def _rows(data: np.ndarray, w: int) -> np.ndarray:
    """``data`` (n, ...) padded with zeros to a multiple of ``w`` rows (at least one row)."""
    n = max(1, -(-len(data) // w)) * w
    if n == len(data):
        return data
    out = np.zeros((n, *data.shape[1:]), dtype=data.dtype)
    out[: len(data)] = data
    return out


def _textures(
    staging: layout.Staging, ctx, limits: gl_limits.GLLimits
) -> list[tuple[int, int, list]]:
    """RGBA32F (and R32UI flags) textures of the texture path: one set per chunk of
    triangles [a, b) whose texture fits GL_MAX_TEXTURE_SIZE rows (one chunk unless the
    mesh is very large; :func:`~glshade.gpu.limits.texture_chunks`)."""
    w = staging.width
    top = limits.max_texture_size
    out = []
    try:
        for a, b in gl_limits.texture_chunks(staging.m, staging.vec4s, w, top):
            texels, flags = _chunk_data(staging, a, b)
            texs = []
            out.append((a, b, texs))
            with gl_limits.refused(f"a {w}x{len(texels) // w} RGBA32F texture", limits):
                texs.append(ctx.texture((w, len(texels) // w), 4, texels, dtype="f4"))
                if flags is not None:
                    texs.append(ctx.texture((w, len(flags) // w), 1, flags, dtype="u4"))
            for tex in texs:
                tex.filter = (ctx.NEAREST, ctx.NEAREST)
    except BaseException:
        for _, _, texs in out:
            for tex in texs:
                tex.release()
        raise
    return out


def _render(d: Draw, vao, prog) -> None:
    """Draw one mesh's triangles with ``vao``: in one call, or chunk by chunk with each
    chunk's per-triangle textures bound (units 1 and 2, as :meth:`Renderer._bind` sets)."""
    if not d.chunks:
        _set(prog, "u_out_tri_base", 0)  # the triangle output (glshade.gpu.outputs)
        vao.render(vertices=3 * d.geom.count)
        return
    for a, b, texs in d.chunks:
        for unit, tex in enumerate(texs, start=1):
            tex.use(unit)
        _set(prog, "u_tri_base", a)
        _set(prog, "u_out_tri_base", a)
        vao.render(first=3 * a, vertices=3 * (b - a))


def _block_writer(d: Draw):
    """``upload(slice)``: upload those triangles' records of the attribute path (the
    relight calls it as each block is done, overlapping the upload with the next blocks'
    numpy); None for the texture path, which uploads whole textures after."""
    records, vbo = d.staging.records, d.shading_vbo
    if records is None or vbo is None:
        return None
    size = records.shape[1] * records.itemsize

    def upload(sl: slice) -> None:
        vbo.write(records[sl], offset=sl.start * size)

    return upload


def _write_staging(d: Draw) -> None:
    """Upload a draw's per-triangle arrays again after a relight rewrote them."""
    st = d.staging
    if st.records is not None:
        d.shading_vbo.write(st.records)
    elif st.texels is not None:
        for a, b, texs in d.chunks:
            texels, flags = _chunk_data(st, a, b)
            texs[0].write(texels)
            if flags is not None:
                texs[1].write(flags)


@dataclass(eq=False)
class Draw:
    """One mesh's draw: its variant, numpy setup and GL objects."""

    item: object
    variant: Variant
    geom: setup.Geometry
    shade: Shading
    prog: object
    defines: dict
    geometry_vbo: object = None
    shading_vbo: object = None
    textures: list = field(default_factory=list)
    base_texture: object = None  # the mesh's base-colour texture (material.glsl)
    chunks: list = field(default_factory=list)  # texture path: (first, stop, textures)
    vao: object = None
    buffers: list = field(default_factory=list)  # (vbo, [(name, fmt, bytes)])
    layout: dict = field(default_factory=dict)
    staging: layout.Staging | None = None  # the upload arrays the relights rewrite in place
    cache: dict = field(default_factory=dict)  # what relights reuse (setup.shading)
    method: object = None  # the glshade.methods.Method of the draw
    uniforms: dict = field(default_factory=dict)  # the method's own uniforms
    index: int = 0  # the mesh's index in the scene (the id output)

    def describe(self) -> dict:
        return {
            "mesh": self.item.mesh.name,
            "triangles": self.geom.count,
            "effects": self.variant.effects,
            "defines": self.defines,
            "bytes_per_triangle": dict(self.layout),
            "culled_triangles": self.shade.stats,
            "mesh_report": self.item.report(),
        }

    def gl_objects(self) -> list:
        """The GL objects this draw holds (released with it)."""
        objs = (self.vao, self.geometry_vbo, self.shading_vbo, self.base_texture, *self.textures)
        return [obj for obj in objs if obj is not None]

    def release(self) -> None:
        for obj in self.gl_objects():
            obj.release()
        self.vao = self.geometry_vbo = self.shading_vbo = None
        self.textures, self.chunks = [], []
        self.base_texture = None


@dataclass(eq=False)
class Prepared:
    """A scene set up and uploaded: draw it, relight it, read it, release it."""

    scene: Scene
    frame: camera_mod.Frame
    offset: np.ndarray
    mvp: np.ndarray
    lights: tuple
    draws: list
    setup_seconds: float
    ctx: object = None  # the moderngl context the draws live in
    plan: setup.ScenePlan | None = None  # what glshade.geometry.setup.plan_scene decided
    framing: tuple | None = None  # (bounds, farthest point): what set_camera frames with
    owner: Owner | None = None  # the thread of the Renderer that made it
    outputs: tuple = ("color",)  # glshade.gpu.outputs names compiled in
    normal_space: str = "world"

    @property
    def triangles(self) -> int:
        return sum(d.geom.count for d in self.draws)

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
        if not self.draws:
            return
        if self.ctx is None or _released(self.ctx):
            self.draws = []  # the GL objects went with their context
            return
        if self.owner is not None:
            self.owner.check("a prepared scene (like its Renderer)")
        self.ctx.__enter__()  # another Renderer may have taken the thread since
        for d in self.draws:
            d.release()
        self.draws = []

    def __enter__(self) -> Prepared:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _expect(where: str, value: object, kind, what: str) -> None:
    """A SceneError at the public call when ``value`` is not a ``kind``."""
    if not isinstance(value, kind):
        raise SceneError(f"{where} must be {what}, not {type(value).__name__}")


def _light_list(lights: object) -> tuple:
    """``lights`` as a tuple of Light, else a SceneError naming what it got."""
    if isinstance(lights, (str, bytes, Light)) or not isinstance(lights, Iterable):
        raise SceneError(f"lights must be a list of glshade.Light, not {type(lights).__name__}")
    out = tuple(lights)
    for li in out:
        _expect("lights", li, Light, "a list of glshade.Light")
    return out


def _released(ctx) -> bool:
    """Whether a moderngl context was released (its objects then are gone too)."""
    return type(getattr(ctx, "mglo", None)).__name__ == "InvalidObject"


#: One process-wide renderer per thread (a GL context belongs to one thread at a time).
_defaults: PerThread[Renderer] = PerThread(
    Renderer, lambda r, backend: r.ctx is None or (backend != "auto" and r.backend != backend)
)


def default_renderer(backend: str = "auto") -> Renderer:
    """This thread's process-wide renderer, made on first use in the thread (nothing is
    created at import); another thread gets its own."""
    return _defaults.get(backend)


def release_default() -> None:
    """Release this thread's :func:`default_renderer` (a thread that is done rendering
    frees its context; the next :func:`render` in it makes a new one)."""
    r = _defaults.peek()
    if r is not None:
        r.release()


def render(scene: Scene, backend: str = "auto", **kwargs) -> RenderResult:
    """Render with this thread's process-wide :func:`default_renderer` (works from any
    thread: each thread has its own context)."""
    return default_renderer(backend).render(scene, **kwargs)
