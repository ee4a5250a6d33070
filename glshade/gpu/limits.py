"""What this GL can hold, checked before asking it, and its refusals as RenderErrors.

The renderer calls these few functions: :func:`check_target` before a render (image size
against ``GL_MAX_RENDERBUFFER_SIZE`` / ``GL_MAX_VIEWPORT_DIMS`` / ``GL_MAX_TEXTURE_SIZE``,
MSAA samples against the counts the GL and moderngl accept), :func:`refused` around
every GL object it creates (a refusal the limits do not predict, such as llvmpipe's
per-attachment memory cap on a 16384² float target, becomes a RenderError naming the
object, its size and the GL, not a raw ``moderngl.Error``), :func:`texture_chunks` for
the per-triangle texture (its height is capped by ``GL_MAX_TEXTURE_SIZE``: past it the
draw is split), and :func:`float32_uniform` for uniforms computed in float64.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass

import numpy as np

from glshade.errors import RenderError
from glshade.numeric import FLOAT32_MAX, scaled_norm


@dataclass(frozen=True)
class GLLimits:
    """The renderer, version and the limits glshade cares about, of one context.

    The defaults are Mesa llvmpipe's, for planning a render with no context (tests, the
    bench's numpy-only timings). :attr:`max_size` is the largest image side: the least of
    ``GL_MAX_TEXTURE_SIZE``, ``GL_MAX_RENDERBUFFER_SIZE`` and ``GL_MAX_VIEWPORT_DIMS``.
    """

    backend: str = ""
    vendor: str = ""
    renderer: str = ""
    version: str = ""
    glsl: str = ""
    max_size: int = 16384
    max_texture_size: int = 16384
    max_renderbuffer_size: int = 16384
    max_viewport: str = "16384x16384"
    max_samples: int = 4
    max_vertex_attribs: int = 16
    max_fragment_input_components: int = 128

    @classmethod
    def of(cls, ctx, backend: str, glsl: str) -> GLLimits:
        """The limits of a moderngl context (``glsl``: its shading-language version)."""
        gi = ctx.info
        return cls(
            backend=backend,
            vendor=gi["GL_VENDOR"],
            renderer=gi["GL_RENDERER"],
            version=gi["GL_VERSION"],
            glsl=gi.get("GL_SHADING_LANGUAGE_VERSION") or glsl,
            max_size=int(
                min(
                    gi["GL_MAX_TEXTURE_SIZE"],
                    gi["GL_MAX_RENDERBUFFER_SIZE"],
                    *gi["GL_MAX_VIEWPORT_DIMS"],
                )
            ),
            max_texture_size=int(gi["GL_MAX_TEXTURE_SIZE"]),
            max_renderbuffer_size=int(gi["GL_MAX_RENDERBUFFER_SIZE"]),
            max_viewport="x".join(str(int(x)) for x in gi["GL_MAX_VIEWPORT_DIMS"]),
            max_samples=int(ctx.max_samples),
            max_vertex_attribs=int(gi["GL_MAX_VERTEX_ATTRIBS"]),
            max_fragment_input_components=int(gi["GL_MAX_FRAGMENT_INPUT_COMPONENTS"]),
        )

    def as_dict(self) -> dict[str, str | int]:
        """Every field by name (``glshade info``, the bench's metadata)."""
        return asdict(self)

    @property
    def software(self) -> bool:
        """A CPU rasterizer (Mesa llvmpipe, softpipe, swrast): it draws on the host's
        threads, and waits for a draw inside the next command that reads its target."""
        return any(n in self.renderer.lower() for n in ("llvmpipe", "softpipe", "swrast"))

    @property
    def gl_name(self) -> str:
        """The renderer's name for messages (``"this GL"`` when unknown)."""
        return self.renderer or "this GL"


def sample_counts(max_samples: int) -> tuple[int, ...]:
    """The MSAA sample counts a render may ask for: 0 (off) and the powers of two up to
    ``max_samples`` (``GL_MAX_SAMPLES``). moderngl refuses any other count ("the number of
    samples is invalid"), and GL 3.3 has no query for the counts a format supports."""
    out, n = [0], 1
    while n <= max_samples:
        out.append(n)
        n *= 2
    return tuple(out)


def check_target(limits: GLLimits, size: tuple[int, int], samples: int) -> None:
    """Raise RenderError when an image of ``size`` (width, height) with ``samples`` cannot
    be a render target of this GL.

    Parameters
    ----------
    limits : GLLimits
        :attr:`glshade.gpu.context.GLContext.limits`.
    size : (int, int)
    samples : int
    """
    w, h = size
    top = limits.max_size
    if w > top or h > top:
        named = ", ".join(
            f"{key} = {value}"
            for key, value in (
                ("GL_MAX_RENDERBUFFER_SIZE", limits.max_renderbuffer_size),
                ("GL_MAX_TEXTURE_SIZE", limits.max_texture_size),
                ("GL_MAX_VIEWPORT_DIMS", limits.max_viewport),
            )
        )
        raise RenderError(
            f"render.size = [{w}, {h}] exceeds this GL's limit of {top} pixels per side "
            f"({named}; {limits.renderer or 'unknown GL'})"
        )
    allowed = sample_counts(limits.max_samples)
    if samples not in allowed:
        what = "exceeds" if samples > limits.max_samples else "is not a count allowed by"
        raise RenderError(
            f"render.samples = {samples} {what} this GL's limit of {limits.max_samples} "
            f"MSAA samples (GL_MAX_SAMPLES); use one of: {', '.join(map(str, allowed))}"
        )


def check_lut(limits: GLLimits, settings) -> None:
    """A specular lookup table wider than GL_MAX_TEXTURE_SIZE is a RenderError."""
    top = limits.max_texture_size
    if settings.specular_lut and settings.lut_size > top:
        raise RenderError(
            f"render.lut_size = {settings.lut_size} exceeds this GL's GL_MAX_TEXTURE_SIZE = "
            f"{top}; use a smaller lookup table"
        )


@contextmanager
def refused(
    what: str, limits: GLLimits | None = None, hint: str = "use a smaller size or fewer samples"
) -> Iterator[None]:
    """Turn a GL refusal inside the block into a RenderError naming ``what`` (the object
    and its size) and the GL, e.g. ``with refused("a 16384x16384 RGBA32F target (4.0
    GiB)"): ...``."""
    import moderngl

    try:
        yield
    except moderngl.Error as exc:
        gl = "this GL" if limits is None else limits.gl_name
        raise RenderError(f"{gl} refused {what}: {exc}; {hint}") from None


def target_bytes(size: tuple[int, int], samples: int) -> int:
    """Bytes of the RGBA32F colour and 32-bit depth of one render target (per sample)."""
    return size[0] * size[1] * (16 + 4) * max(1, samples)


def describe_target(size: tuple[int, int], samples: int) -> str:
    """``"a 16384x16384 RGBA32F target with 4 samples (20.0 GiB)"``, for messages."""
    s = f" with {samples} samples" if samples else ""
    return (
        f"a {size[0]}x{size[1]} RGBA32F target{s} ({target_bytes(size, samples) / 2**30:.1f} GiB)"
    )


def texture_chunks(m: int, vec4s: int, width: int, max_rows: int) -> list[tuple[int, int]]:
    """Triangle ranges [start, stop) whose per-triangle texture fits the GL.

    Triangle t of a chunk reads its ``vec4s`` texels from index ``t' * vec4s`` of the
    chunk's own texture (``t'`` = gl_PrimitiveID, which restarts at 0 with every draw
    call), in rows of ``width`` texels; a texture may have at most ``max_rows`` rows
    (``GL_MAX_TEXTURE_SIZE``). One range when everything fits.

    Returns
    -------
    list of (int, int)
    """
    if width > max_rows:
        raise RenderError(
            f"the per-triangle texture is {width} texels wide, beyond this GL's "
            f"GL_MAX_TEXTURE_SIZE = {max_rows}"
        )
    per = max(1, (max_rows * width) // max(1, vec4s))
    return [(a, min(m, a + per)) for a in range(0, max(m, 1), per)]


#: Farthest a point light or an eye goes up to the shader, in scene radii (in the shader's
#: frame): |v|² must stay finite in float32 (it overflows at ~1.8e19), and moving a light
#: that far in along its direction changes L by less than 1e-18, far below float32's ulp.
FAR = 1e18


def in_frame(offset: np.ndarray, scale: float):
    """``to_frame(p)``: a world point (3,) in the shader's frame ``(p - offset) / scale``
    as (3,) float64, moved in along its direction to :data:`FAR` when farther (a point
    light at 1e39 was inf in float32, its shading wrong)."""
    offset = np.asarray(offset, dtype=np.float64)

    def to_frame(p) -> np.ndarray:
        q = (np.asarray(p, dtype=np.float64) - offset) / scale
        n = float(scaled_norm(q))
        return q * (FAR / n) if n > FAR else q

    return to_frame


def float32_uniform(name: str, value) -> np.ndarray:
    """``value`` as float32 for a uniform, or a RenderError naming the uniform when a
    float64 value (a matrix, an eye or light position) lies beyond the float32 range."""
    a = np.asarray(value, dtype=np.float64)
    if not np.isfinite(a).all() or np.abs(a).max(initial=0.0) > FLOAT32_MAX:
        raise RenderError(
            f"uniform {name} = {a.ravel()[:4].tolist()}... is beyond the float32 range "
            f"(±{FLOAT32_MAX:.4g}) the GPU computes in"
        )
    return a.astype(np.float32)
