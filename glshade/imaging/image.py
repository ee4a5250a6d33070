"""Images in and out: the public names of :mod:`glshade.imaging`, gathered from the modules
that define them (kept so that ``from glshade.imaging.image import save_png`` goes on
working).

- :mod:`glshade.imaging.srgb`: the sRGB curve and 8-bit quantization (:func:`to_uint8`);
- :mod:`glshade.imaging.save`: PNG and ``.npy`` files, PNG bytes;
- :mod:`glshade.imaging.colormap`: heatmaps and colour bars;
- :mod:`glshade.imaging.grid`: labelled grids;
- :mod:`glshade.files`: the atomic writes all of them use.

Pure numpy and pillow; nothing here touches OpenGL.
"""

from __future__ import annotations

from glshade.files import discard_pending_writes, remove_temporaries
from glshade.imaging.colormap import COLORMAPS, colorbar, heatmap
from glshade.imaging.grid import grid
from glshade.imaging.save import (
    IMAGE_EXTENSIONS,
    check_compression,
    png_bytes,
    save_image,
    save_npy,
    save_png,
    save_png8,
)
from glshade.imaging.srgb import ENCODINGS, linear_to_srgb, srgb_to_linear, to_uint8

__all__ = [
    "COLORMAPS",
    "ENCODINGS",
    "IMAGE_EXTENSIONS",
    "check_compression",
    "colorbar",
    "discard_pending_writes",
    "grid",
    "heatmap",
    "linear_to_srgb",
    "png_bytes",
    "remove_temporaries",
    "save_image",
    "save_npy",
    "save_png",
    "save_png8",
    "srgb_to_linear",
    "to_uint8",
]
