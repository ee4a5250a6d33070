"""Methods side by side on one scene, with |difference| heat maps against one of them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from glshade.imaging.colormap import heatmap
from glshade.imaging.grid import grid
from glshade.imaging.save import png_bytes, save_image
from glshade.methods import registry
from glshade.scene.model import REFERENCE, Scene


@dataclass
class CompareResult:
    """Renders of several methods and their differences against ``against``.

    Attributes
    ----------
    images : dict[str, RenderResult]
    against : str
    diffs : dict[str, (h, w) float32]
        max over RGB of |image - image[against]|, linear, on pixels covered in both.
    stats : dict[str, dict]
        ``rmse`` and ``max`` of that difference over covered pixels.
    image : (H, W, 4) float32
        The labelled grid: renders on top, heat maps below (shared scale ``vmax``).
    """

    images: dict
    against: str
    diffs: dict
    stats: dict
    vmax: float
    image: np.ndarray = field(repr=False)

    def save(self, path, encoding: str = "srgb"):
        return save_image(path, self.image, encoding=encoding)

    def _repr_png_(self) -> bytes:
        return png_bytes(self.image)

    def __repr__(self) -> str:
        """One line: the reference method and each method's RMSE in 8-bit steps."""
        rmse = ", ".join(f"{m} {255 * s['rmse']:.2f}" for m, s in self.stats.items())
        h, w = self.image.shape[:2]
        return (
            f"CompareResult(against={self.against!r}, rmse/255: {rmse}; "
            f"vmax {255 * self.vmax:.1f}/255, grid {w}x{h})"
        )


def compare(
    scene: Scene,
    methods: tuple[str, ...] | list[str] | None = None,
    against: str | None = None,
    renderer=None,
    vmax: float | None = None,
    title: str | None = None,
) -> CompareResult:
    """Render ``scene`` with each method and build the comparison grid.

    Parameters
    ----------
    methods : methods to show, any registered ones (default: the five of SPEC §3, plus
        ``reference`` when the scene's meshes are analytic builtins).
    against : the method the heat maps compare with (default ``reference`` for analytic
        builtins, shown or not, else ``lee-jen``).
    renderer : a :class:`~glshade.gpu.renderer.Renderer` (default: the process-wide one).
    vmax : heat-map scale in linear intensity (default: the largest difference shown).
    """
    from glshade.gpu.renderer import default_renderer

    analytic = all(m.mesh.analytic.get("kind") for m in scene.meshes)
    if methods is None:
        methods = registry.method_names(reference=analytic, builtin=True)
    methods = [registry.check_name(m, "--methods") for m in dict.fromkeys(methods)]
    if against is None:
        against = REFERENCE if analytic else "lee-jen"
    against = registry.check_name(against, "--against")
    r = renderer if renderer is not None else default_renderer()
    images = {m: r.render(scene.with_render(method=m)) for m in dict.fromkeys([*methods, against])}
    ref = images[against]
    diffs, stats = {}, {}
    for m in methods:
        img = images[m]
        both = img.mask & ref.mask
        d = np.abs(img.color[..., :3] - ref.color[..., :3]).max(axis=2)
        d = np.where(both, d, 0.0).astype(np.float32)
        diffs[m] = d
        vals = d[both]
        stats[m] = {
            "rmse": float(np.sqrt(np.mean(vals**2))) if vals.size else 0.0,
            "max": float(vals.max()) if vals.size else 0.0,
        }
    scale = vmax if vmax is not None else max([s["max"] for s in stats.values()] + [1e-6])
    tiles, labels = [], []
    for m in methods:
        tiles.append(images[m].color)
        labels.append(m)
    for m in methods:
        both = images[m].mask & ref.mask
        tiles.append(heatmap(diffs[m], vmax=scale, mask=both))
        s = stats[m]
        labels.append(f"RMSE {255 * s['rmse']:.2f} max {255 * s['max']:.1f} /255")
    clipped = " clipped" if any(s["max"] > scale for s in stats.values()) else ""
    rows = [title or "shading", f"|diff| vs {against}, 0..{255 * scale:.1f}/255{clipped}"]
    image = grid(tiles, labels, ncols=len(methods), row_titles=rows)
    return CompareResult(images, against, diffs, stats, scale, image)
