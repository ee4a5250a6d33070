"""The renderer: setup -> uploads -> binding -> draw -> read-back, on one headless context.

One :class:`Renderer` holds one headless context and serves many renders; each render
creates and releases its buffers, so nothing grows per frame (programs, lookup tables and
the last render target are cached). The stages live beside it, split by job as pygfx
splits its engine: :mod:`~glshade.gpu.targets` (framebuffers, the MSAA resolve),
:mod:`~glshade.gpu.passes` (a frame's passes and their programs),
:mod:`~glshade.gpu.upload` (buffers, textures, vertex arrays, :class:`~glshade.gpu.upload.Draw`),
:mod:`~glshade.gpu.bind` (GL state and uniforms) and :mod:`~glshade.gpu.result`
(:class:`~glshade.gpu.result.RenderResult` and the read-back). Besides those and
:mod:`glshade.gpu.context`, nothing in glshade talks to OpenGL.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import replace
from typing import TYPE_CHECKING

from glshade.errors import RenderError
from glshade.geometry import setup, shadowing
from glshade.gpu import culling
from glshade.gpu import limits as gl_limits
from glshade.gpu import outputs as outputs_mod
from glshade.gpu import passes as passes_mod
from glshade.gpu import readback as readback_mod
from glshade.gpu import shadows as shadows_mod
from glshade.gpu import upload as upload_mod
from glshade.gpu.bind import PROGRAM, apply_state, describe_draw
from glshade.gpu.context import GLContext, create_context
from glshade.gpu.pool import BufferPool
from glshade.gpu.prepared import Prepared, expect, light_list
from glshade.gpu.readback import Encoder8, check_color_read
from glshade.gpu.result import RenderResult, read_planes
from glshade.gpu.shaders import ProgramCache
from glshade.gpu.targets import RenderTargets
from glshade.gpu.threads import Owner
from glshade.methods.registry import get_method
from glshade.methods.variant import ordered_lights
from glshade.scene.model import Camera, Light, Scene

if TYPE_CHECKING:
    import moderngl


#: What :meth:`Renderer.draw` draws: the scene (None) or one of its floors.
FLOORS = (None, "fragment", "raster")


class Renderer:
    """A headless OpenGL context and everything cached on it.

    Renders scenes in one call (:meth:`render`), or in steps that let a prepared scene be
    drawn, relit and re-viewed many times without setting it up again (:meth:`prepare`,
    :meth:`draw`, :meth:`read`, :meth:`relight`, :meth:`set_camera`). A renderer belongs
    to the thread that made it (:mod:`glshade.gpu.threads`).

    Parameters
    ----------
    backend : {"auto", "egl", "osmesa"}
        Which headless backend makes the context: ``"auto"`` tries EGL, then OSMesa.
    context : GLContext, optional
        An existing context to share (then ``backend`` is ignored and the context is not
        released with the renderer).
    device : int, optional
        The EGL device (:func:`glshade.gpu.context.create_context`; default
        ``$GLSHADE_EGL_DEVICE``).

    Attributes
    ----------
    gl : GLContext
    ctx : moderngl.Context or None
        The moderngl context (None once released).
    limits : dict
        The context's limits and names (``renderer``, ``max_texture_size``, ...).
    programs : ProgramCache
        The compiled programs, by file and defines.

    Raises
    ------
    BackendError
        No headless context could be made (the message says what to install).

    Examples
    --------
    >>> with Renderer() as r:                                     # doctest: +SKIP
    ...     result = r.render(scene)
    ...     result.save("out.png")
    >>> with Renderer() as r, r.prepare(scene) as p:              # doctest: +SKIP
    ...     for lights in turning:
    ...         r.relight(p, lights)
    ...         r.draw(p)
    ...         frames.append(r.read(p, color="srgb8").color8)
    """

    def __init__(
        self, backend: str = "auto", context: GLContext | None = None, device: int | None = None
    ) -> None:
        self._owns = context is None
        self._owner = Owner()
        if context is None:  # a device only where one is asked for (else $GLSHADE_EGL_DEVICE)
            context = create_context(backend) if device is None else create_context(backend, device)
        self.gl = context
        #: The moderngl context; None once :meth:`release` ran.
        self.ctx: moderngl.Context | None = context.ctx
        self.limits = self.gl.limits
        self.programs = ProgramCache(context.ctx)
        self._luts: dict[tuple[float, int], moderngl.Texture] = {}
        self._targets = RenderTargets(context.ctx, self.limits)
        self._readback = Encoder8(context.ctx, self.limits, context.finish)
        #: a released scene's vertex buffers, kept for the next prepare to write into
        self._pool = BufferPool(context.ctx)
        #: the draw framebuffer of a draw(resolve=False) not resolved yet
        self._unresolved: moderngl.Framebuffer | None = None

    # -- lifetime --------------------------------------------------------------------------
    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def release(self) -> None:
        """Free every GL object this renderer made, and the context if it owns it.

        Safe to call twice; any later call on the renderer is a RenderError.
        """
        if self.ctx is None:
            return
        self._use()
        self._pool.close()
        self.programs.release()
        for tex in self._luts.values():
            tex.release()
        self._luts.clear()
        self._targets.release()
        self._unresolved = None
        self._readback.release()
        if self._owns:
            self.gl.release()
        self.ctx = None

    @property
    def backend(self) -> str:
        """The headless backend in use: ``"egl"`` or ``"osmesa"``."""
        return self.gl.backend

    def _live(self) -> moderngl.Context:
        """The context, a RenderError once the renderer was released."""
        if self.ctx is None:
            raise RenderError("this Renderer was released; make a new one")
        return self.ctx

    def _use(self) -> moderngl.Context:
        """Make this renderer's context current on the calling thread, and return it: a
        second Renderer made in the same thread takes the thread over, and GL calls (and
        releases) would otherwise go to its context. A released renderer, or a call from a
        thread other than its creator's (see :mod:`glshade.gpu.threads`), is a
        RenderError."""
        ctx = self._live()
        self._owner.check()
        ctx.__enter__()
        return ctx

    # -- checks ----------------------------------------------------------------------------
    def check(self, scene: Scene) -> None:
        """Check a scene's render settings against what this context can do.

        Parameters
        ----------
        scene : Scene

        Raises
        ------
        RenderError
            The size, samples or specular lookup table exceed the context's limits.
        """
        gl_limits.check_target(self.limits, scene.render.size, scene.render.samples)
        gl_limits.check_lut(self.limits, scene.render)

    def _lut(self, shininess: float, n: int) -> moderngl.Texture:
        """The specular lookup texture of ``(shininess, n)``, made once and cached."""
        key = (float(shininess), int(n))
        tex = self._luts.get(key)
        if tex is None:
            tex = self._luts[key] = upload_mod.lut_texture(self._live(), self.limits, shininess, n)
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
            Force fields of :class:`~glshade.methods.variant.Variant` (e.g.
            ``{"specular": True}`` to compile the specular path into a matte scene); for
            tests and the bench.
        outputs : str or tuple of str, optional
            Extra outputs besides colour (``"depth,normal"``; see :meth:`prepare`), in
            ``result.outputs``.
        normal_space : {"world", "camera"}
            The axes of the ``normal`` output.
        color : {"float", "srgb8", "linear8"}
            How the colour is read back; see :meth:`read`.

        Returns
        -------
        RenderResult
            With ``info["total_seconds"]`` the time of the whole call.

        Raises
        ------
        SceneError
            ``scene`` is not a Scene, or an output name is unknown.
        RenderError
            The settings exceed this context's limits, the GL refused a buffer or target,
            a shader failed to compile, or the renderer was released or belongs to another
            thread.
        """
        check_color_read(color)
        t0 = time.perf_counter()
        prepared = self.prepare(
            scene,
            unnormalized_lee_jen=unnormalized_lee_jen,
            variant_overrides=variant_overrides,
            outputs=outputs,
            normal_space=normal_space,
            _once=True,  # drawn once: the relights' arrays go before the upload
        )
        try:
            self.draw(prepared)
            result = self.read(prepared, color=color)
            if explain:
                result.info["pixels"] = culling.explain_pass(
                    self._live(), self.programs, self._lut, prepared
                )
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
        _once: bool = False,
    ) -> Prepared:
        """Numpy setup, programs and uploads of a scene, ready to :meth:`draw` many times.

        Parameters
        ----------
        scene : Scene
        unnormalized_lee_jen, variant_overrides
            As :meth:`render`.
        outputs : str or tuple of str, optional
            Names of :data:`glshade.gpu.outputs.OUTPUTS` (default colour only), compiled
            into the same pass as extra render targets.
        normal_space : {"world", "camera"}
            The axes of the ``normal`` output (camera: OpenGL convention).

        Returns
        -------
        Prepared
            The caller releases it (``with renderer.prepare(scene) as p: ...``).

        Raises
        ------
        SceneError
            ``scene`` is not a Scene, or an output name is unknown.
        RenderError
            As :meth:`render`; nothing made stays.
        """
        expect("scene", scene, Scene, "a glshade.Scene (glshade.load_scene reads a file)")
        outputs = outputs_mod.parse_outputs(outputs)
        if normal_space not in outputs_mod.NORMAL_SPACES:
            raise RenderError(
                f"normal_space = {normal_space!r}; use one of: "
                + ", ".join(outputs_mod.NORMAL_SPACES)
            )
        ctx = self._use()
        self.check(scene)
        t0 = time.perf_counter()
        plan = setup.plan_scene(
            scene,
            self.limits,
            unnormalized_lee_jen=unnormalized_lee_jen,
            variant_overrides=outputs_mod.variant_overrides(
                outputs, get_method(scene.render.method, "render.method"), variant_overrides
            ),
        )
        prepared = Prepared.of_plan(plan, ctx, self._owner, outputs, normal_space)
        try:
            for index, draw in enumerate(plan.draws):
                defines = {**draw.defines, **outputs_mod.defines(outputs, draw.method)}
                prog = self.programs.get(PROGRAM, defines)  # compile errors first
                if outputs_mod.data_pass(scene.render.samples, outputs):
                    self.programs.get(PROGRAM, outputs_mod.data_pass_defines(defines))
                d = upload_mod.make_draw(
                    ctx, self.limits, plan, draw, prog, defines, index, once=_once, pool=self._pool
                )
                prepared.draws.append(d)
            maps = [s.map for s in plan.shadows if s.map is not None]
            if maps:  # only where a light's map was made
                top = self.limits.max_texture_size
                prepared.shadows = shadows_mod.ShadowMaps(ctx, self.programs, maps, top)
        except BaseException:
            prepared.release()
            raise
        finally:  # what the last scene left and this one did not take
            self._pool.clear()
        prepared.setup_seconds = time.perf_counter() - t0
        return prepared

    def relight(self, prepared: Prepared, lights: Iterable[Light]) -> None:
        """New light directions, positions and colours for a prepared scene.

        The per-triangle values that depend on the lights are recomputed and uploaded
        again; geometry and programs stay. The next :meth:`draw` equals :meth:`render` of
        the scene with these lights, bit for bit.

        Parameters
        ----------
        prepared : Prepared
        lights : iterable of Light
            As many of each type as the scene was prepared with.

        Raises
        ------
        SceneError
            ``lights`` is not a list of Light.
        RenderError
            The number or types of lights change (:meth:`prepare` again).
        """
        expect("prepared", prepared, Prepared, "what Renderer.prepare returned")
        lights = light_list(lights)
        self._use()
        lights = ordered_lights(tuple(lights))
        old = prepared.lights
        if [li.type for li in lights] != [li.type for li in old]:
            raise RenderError(
                "relight keeps the number and types of lights; prepare the "
                "scene again to change them"
            )
        prepared.lights = lights
        self._reshade(prepared, lights_moved=True, eye_moved=False)

    def set_camera(
        self, prepared: Prepared, camera: Camera | None, lights: Iterable[Light] | None = None
    ) -> None:
        """Move the camera of a prepared scene without setting it up again.

        The geometry, normals and programs stay; the matrices are uniforms. Per-triangle
        data are recomputed only where they depend on the eye: ``walia-singh`` with a
        specular term: its specular control values are cosines with the per-keypoint half
        vectors, which follow the viewer (with a perspective camera through per-keypoint
        eye terms). Those draws (:meth:`~glshade.methods.Method.depends_on_eye`) recompute
        only those: the diffuse values and their culling bits stay as they were
        (``SetupArgs.eye_only``). With ``render.controls = "gpu"`` the shader forms them
        from the uniforms, so every draw is uniforms only. The image equals :meth:`render`
        of the scene with this camera, bit for bit.

        Parameters
        ----------
        prepared : Prepared
        camera : Camera or None
            The new camera; None frames the scene automatically, as a scene without one.
        lights : iterable of Light, optional
            Replaces the lights in the same pass, as :meth:`relight` would (same number
            and types), for views whose lights move with the camera.

        Raises
        ------
        SceneError
            ``camera`` is not a Camera, or ``lights`` not a list of Light.
        RenderError
            The projection kind changes (perspective <-> orthographic: the programs
            differ), or the number or types of lights do — :meth:`prepare` the scene
            again.
        """
        expect("prepared", prepared, Prepared, "what Renderer.prepare returned")
        expect("camera", camera, (Camera, type(None)), "a glshade.Camera or None")
        if lights is not None:
            lights = light_list(lights)
        self._use()
        scene = replace(prepared.scene, camera=camera)
        frame = prepared._frame_for(camera)
        if lights is not None:
            lights = ordered_lights(tuple(lights))
            if [li.type for li in lights] != [li.type for li in prepared.lights]:
                raise RenderError(
                    "set_camera(lights=...) keeps the number and types of lights; prepare "
                    "the scene again to change them"
                )
        assert frame.normalized is not None, "Prepared._frame_for sets the normalized matrix"
        prepared.scene, prepared.frame, prepared.mvp = scene, frame, frame.normalized
        if lights is not None:
            prepared.lights = lights
            prepared.scene = replace(scene, lights=tuple(lights))
        self._reshade(prepared, lights_moved=lights is not None, eye_moved=True)

    def _reshade(self, prepared: Prepared, lights_moved: bool, eye_moved: bool) -> None:
        """Recompute and upload the per-triangle data of the draws whose method depends on
        what moved (the prepared scene's lights and frame are already the new ones): all
        of it where the lights moved, the eye-dependent part only where the eye alone did.
        The attribute path uploads each block of records as it is done."""
        if lights_moved and prepared.shadows is not None and prepared.plan is not None:
            decisions = shadowing.replan(
                prepared.plan.shadows,
                prepared.lights,
                prepared.scene.bounds,
                prepared.offset,
                prepared.frame.scale,
            )
            prepared.shadows.update(decisions)
        for d in prepared.draws:
            relit = lights_moved and d.method.depends_on_lights(d.variant)
            if not (relit or (eye_moved and d.method.depends_on_eye(d.variant))):
                continue  # nothing per triangle depends on what moved: uniforms only
            upload = upload_mod.block_writer(d)
            d.arrays.shade = setup.shading(
                d.variant,
                d.geom,
                prepared.lights,
                d.item.material,
                prepared.frame,
                prepared.offset,
                out=d.staging.views,
                cache=d.arrays.cache,
                on_block=upload,
                scale=prepared.frame.scale,
                eye_only=not relit,
            )
            if upload is None:
                upload_mod.write_staging(d)

    def draw(
        self,
        prepared: Prepared,
        frames: int = 1,
        finish: bool = True,
        floor: str | None = None,
        resolve: bool = True,
    ) -> None:
        """Clear and draw a prepared scene into the render target (MSAA resolved).

        Parameters
        ----------
        prepared : Prepared
        frames : int
            How many times to clear and draw (the bench times frames this way).
        finish : bool
            Wait for the GL to finish (``glFinish``) before returning.
        floor : {None, "fragment", "raster"}
            A measurement, not a picture: ``"fragment"`` draws the same geometry through
            the same vertex arrays with a pass-through fragment stage (one constant
            colour), ``"raster"`` the same with colour writes off (depth only). The data
            outputs' pass is left out. What a frame costs above these is its shading
            (``glshade bench --only floor``).
        resolve : bool
            ``False`` when only an 8-bit read follows: on a software rasterizer with MSAA
            and data outputs the 8-bit pass then resolves the samples (the same bytes;
            :mod:`glshade.gpu.readback`), a float read first; elsewhere as ``True``.

        Raises
        ------
        RenderError
            The GL refused the render target, or ``floor`` is none of the three.
        """
        expect("prepared", prepared, Prepared, "what Renderer.prepare returned")
        if floor not in FLOORS:
            raise RenderError(f"floor = {floor!r}; use one of: None, 'fragment', 'raster'")
        ctx = self._use()
        settings = prepared.scene.render
        draw_fbo, resolve_fbo, data_fbo = self._targets.get(
            settings.size, settings.samples, prepared.outputs
        )
        if prepared.shadows is not None:  # the depth pass, where the lights moved
            prepared.shadows.render(prepared.draws)
        ctx.viewport = (0, 0, *settings.size)
        apply_state(ctx, settings.cull)
        # with MSAA and data outputs, a second single-sampled pass takes them at the pixel
        # centres (glshade.gpu.outputs.build_targets)
        passes = (draw_fbo, data_fbo) if data_fbo is not resolve_fbo else (draw_fbo,)
        self._unresolved = None
        # the 8-bit pass may resolve (with a data pass; else the depth needs the blit)
        leave = not resolve and self.limits.software and len(passes) == 2 and floor is None
        for fbo in passes if floor is None else (draw_fbo,):
            prog_of = passes_mod.programs_of(self.programs, prepared, fbo is not draw_fbo, floor)
            passes_mod.draw_pass(fbo, prepared, prog_of, self._lut, frames, floor)
            if fbo is draw_fbo and draw_fbo is not resolve_fbo:
                if leave:
                    self._unresolved = draw_fbo
                else:
                    if finish and self.limits.software:  # llvmpipe would wait in the blit,
                        self.gl.finish()  # with the GIL held (glshade.gpu.nogil)
                    ctx.copy_framebuffer(resolve_fbo, draw_fbo)
        if finish:
            self.gl.finish()  # the GIL released while the GL works (glshade.gpu.nogil)

    def read(self, prepared: Prepared, color: str = "float") -> RenderResult:
        """The last :meth:`draw` as a :class:`RenderResult`.

        Colour, window depth and the outputs the scene was prepared with are each read
        straight into their array and flipped to row 0 on top as a view (no second
        full-image copy). The draw is untouched: it can be read both ways.

        Parameters
        ----------
        prepared : Prepared
        color : {"float", "srgb8", "linear8"}
            ``"float"`` reads the linear float RGBA (``result.color``); ``"srgb8"`` or
            ``"linear8"`` instead encodes it to 8 bits on the GPU and reads those
            (``result.color8``, a quarter of the bytes; ``result.color`` is None), equal to
            :func:`~glshade.imaging.srgb.to_uint8` of the float read
            (:mod:`glshade.gpu.readback`).

        Returns
        -------
        RenderResult

        Raises
        ------
        RenderError
            ``color`` is none of the three.
        """
        expect("prepared", prepared, Prepared, "what Renderer.prepare returned")
        check_color_read(color)
        ctx = self._use()
        settings = prepared.scene.render
        size = settings.size
        extra = outputs_mod.targets(prepared.outputs)
        draw_fbo, resolve_fbo, data_fbo = self._targets.get(
            size, settings.samples, prepared.outputs
        )
        color8 = None
        pending = self._unresolved is draw_fbo
        if color != "float" and pending:  # resolved in the 8-bit pass
            samples = settings.samples
            color8 = self._readback.encode(draw_fbo.color_attachments[0], size, color, samples)
        else:
            if pending:  # draw(resolve=False), read as floats after all
                ctx.copy_framebuffer(resolve_fbo, draw_fbo)
                self._unresolved = None
            if color != "float":
                color8 = self._readback.encode(self._targets.resolved_color, size, color)
        colour, depth, out = read_planes(resolve_fbo, data_fbo, size, extra, color == "float")
        if "mask" in prepared.outputs:
            out["mask"] = depth < 1.0
        info = {
            "backend": self.backend,
            "renderer": self.limits.renderer,
            "method": settings.method,
            "size": list(size),
            "samples": settings.samples,
            "draws": [describe_draw(prepared, d) for d in prepared.draws],
            "setup_seconds": prepared.setup_seconds,
            "outputs": list(prepared.outputs),
            "normal_space": prepared.normal_space,
            "readback": color,
        }
        if prepared.plan is not None and any(li.shadows for li in prepared.lights):
            info["shadows"] = shadows_mod.describe(prepared.plan.shadows, prepared.lights)
        result = RenderResult(colour, depth, prepared.frame, info, out, color8)
        if color8 is not None:
            result.color8_encoding = readback_mod.ENCODING[color]
        return result
