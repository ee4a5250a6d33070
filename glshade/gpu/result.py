"""The result of a render, and how its arrays are read back from the resolve target.

:class:`RenderResult` itself is plain numpy (saving, showing and explaining it imports
:mod:`glshade.imaging` and :mod:`glshade.tools` only when asked); :func:`read_planes` is
the read-back that :class:`~glshade.gpu.renderer.Renderer` uses.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from glshade.errors import RenderError
from glshade.gpu import outputs as outputs_mod
from glshade.scene import camera as camera_mod

if TYPE_CHECKING:
    import moderngl


@dataclass
class RenderResult:
    """One rendered image: colour, depth, the extra outputs and what the render did.

    Attributes
    ----------
    color : (h, w, 4) float32, or None
        Linear RGBA, straight alpha, row 0 the top, alpha 1 on the surface and the scene's
        background colour elsewhere. None when the colour was read back as 8 bits only
        (``Renderer.read(prepared, color="srgb8")``).
    depth : (h, w) float32
        Window depth in [0, 1] (1 = background); :meth:`linear_depth` gives distances.
    frame : glshade.scene.camera.Frame
        The camera used (auto-framed when the scene had none).
    info : dict
        What was compiled and culled, bytes uploaded per triangle and timings (see
        :meth:`explain`); ``info["readback"]`` is how the colour was read (``"float"``,
        ``"srgb8"``, ``"linear8"``).
    outputs : dict of str to ndarray
        The extra outputs the scene was prepared with, by name
        (:data:`glshade.gpu.outputs.OUTPUTS`); read them with :meth:`output`.
    color8 : (h, w, 4) uint8, or None
        The colour encoded to 8 bits on the GPU (sRGB colour channels for ``"srgb8"``,
        linear for ``"linear8"``; alpha linear), row 0 the top, contiguous: the bytes
        :func:`~glshade.imaging.srgb.to_uint8` gives of the float colour. None after a
        float read.
    color8_encoding : {"srgb", "linear"} or None
        How ``color8`` was encoded.

    Examples
    --------
    >>> result = glshade.render(scene)                            # doctest: +SKIP
    >>> covered = result.color[result.mask]     # (n, 4) float32  # doctest: +SKIP
    >>> result.save("out.png")                                    # doctest: +SKIP
    """

    color: np.ndarray | None
    depth: np.ndarray
    frame: camera_mod.Frame
    info: dict[str, Any] = field(default_factory=dict)
    outputs: dict[str, np.ndarray] = field(default_factory=dict)
    color8: np.ndarray | None = None
    color8_encoding: str | None = None

    def output(self, name: str) -> np.ndarray:
        """One output by name.

        Parameters
        ----------
        name : str
            ``"color"`` (always there after a float read), or one of the outputs the
            scene was prepared with (``depth``, ``normal``, ``id``, ``triangle``,
            ``mask``; :data:`glshade.gpu.outputs.OUTPUTS`).

        Returns
        -------
        ndarray
            The array, in the shape and dtype :mod:`glshade.gpu.outputs` lists.

        Raises
        ------
        RenderError
            The output was not rendered, or the colour was read as 8 bits only.
        """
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
        """Eye-space distance along the view axis.

        Returns
        -------
        (h, w) float32
            The depth buffer undone through the camera's near and far planes
            (perspective or orthographic); ``inf`` on the background.
        """
        n, f = self.frame.near, self.frame.far
        z = self.depth.astype(np.float64)
        if self.frame.camera.orthographic:
            d = n + z * (f - n)
        else:
            ndc = 2.0 * z - 1.0
            d = 2.0 * n * f / (f + n - ndc * (f - n))
        return np.where(self.mask, d, np.inf).astype(np.float32)

    def save(self, path: str | Path, encoding: str = "srgb") -> None:
        """Write the colour to a file, by extension.

        Parameters
        ----------
        path : str or Path
            ``.png`` (8-bit; written from ``color8`` as it is when that was read in
            ``encoding``) or ``.npy`` (the linear float RGBA). Parent directories are
            made; the write is atomic.
        encoding : {"srgb", "linear"}
            How a PNG's colour channels are encoded (alpha is always linear).

        Raises
        ------
        GlshadeError
            The path cannot be written, or its extension is neither.
        """
        from glshade.imaging.outputs_io import save_color

        save_color(path, self, encoding=encoding)

    def _repr_png_(self) -> bytes:
        from glshade.imaging.save import png_bytes

        if self.color is None and self.color8 is not None and self.color8_encoding == "srgb":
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
        """What this render compiled in and skipped, as text.

        Returns
        -------
        str
            Per draw: the variant's effects, defines, bytes per triangle and culled shares;
            with ``render(..., explain=True)`` also the per-pixel culling shares.
        """
        from glshade.tools.explain import explain_text

        return explain_text(self.info)


def read_planes(
    fbo: moderngl.Framebuffer,
    data: moderngl.Framebuffer,
    size: tuple[int, int],
    extra: Sequence[str],
    float_color: bool,
) -> tuple[np.ndarray | None, np.ndarray, dict[str, np.ndarray]]:
    """Read a resolve target straight into arrays, each flipped to row 0 on top as a view
    (no second full-image copy).

    Parameters
    ----------
    fbo : moderngl.Framebuffer
        The resolved colour at attachment 0.
    data : moderngl.Framebuffer
        The ``extra`` outputs after attachment 0, and the depth (``fbo`` itself without
        MSAA; the single-sampled data pass's target with it).
    size : (w, h)
    extra : sequence of str
        The output targets (:data:`glshade.gpu.outputs.TARGETS`) in attachment order.
    float_color : bool
        Read the float colour (else it is None: the 8-bit read-back encodes it).

    Returns
    -------
    color : (h, w, 4) float32 or None
    depth : (h, w) float32
        Window depth, at the pixel centres.
    outputs : dict of str to ndarray
        Each extra output decoded (:func:`glshade.gpu.outputs.decode`).
    """
    w, h = size
    colour = None
    if float_color:
        colour = np.empty((h, w, 4), dtype=np.float32)
        fbo.read_into(colour, components=4, dtype="f4")
        colour = colour[::-1]
    depth = np.empty((h, w), dtype=np.float32)
    data.read_into(depth, components=1, attachment=-1, dtype="f4")
    depth = depth[::-1]
    mask = depth < 1.0
    out: dict[str, np.ndarray] = {}
    for i, name in enumerate(extra):
        comps, dtype = outputs_mod.FORMATS[name]
        raw = np.empty((h, w, comps) if comps > 1 else (h, w), dtype=np.dtype(dtype))
        data.read_into(raw, components=comps, attachment=i + 1, dtype=dtype)
        out[name] = outputs_mod.decode(name, raw[::-1], mask)
    return colour, depth, out
