"""Methods side by side on one scene, with |difference| heat maps against one of them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from glshade.errors import SceneError
from glshade.imaging.colormap import heatmap
from glshade.imaging.grid import grid
from glshade.imaging.save import png_bytes, save_image
from glshade.methods import registry
from glshade.scene.model import REFERENCE, Scene

#: heat-map scales: one per column (its own max), one per column at its 99th percentile
#: (a few outlying pixels clip), or one shared by all (the largest max)
SCALES = ("column", "robust", "shared")
#: the percentile of a column's covered pixels that a robust scale reaches
ROBUST_PERCENTILE = 99.0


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
    vmax : float
        The largest heat-map scale (the shared one with ``scale = "shared"`` or a given
        ``vmax``), linear.
    image : (H, W, 4) float32
        The labelled grid: renders on top, heat maps below.
    scales : dict[str, float]
        Each column's heat-map scale (linear intensity at the top of the colour map).
    references : dict[str, str]
        The method each one's difference is taken against: ``against``, but for
        ``against = "reference"`` and a method with a lighting model of its own, the
        reference lit with that model (``reference-<model>``,
        :func:`glshade.methods.registry.reference_for`).
    """

    images: dict
    against: str
    diffs: dict
    stats: dict
    vmax: float
    image: np.ndarray = field(repr=False)
    scales: dict = field(default_factory=dict)
    references: dict = field(default_factory=dict)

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
    scale: str = "column",
) -> CompareResult:
    """Render ``scene`` with each method and build the comparison grid.

    Parameters
    ----------
    methods : methods to show, any registered ones (default: the five of SPEC §3, plus
        ``reference`` when the scene's meshes are analytic builtins).
    against : the method the heat maps compare with (default ``reference`` for analytic
        builtins, shown or not, else ``lee-jen``). ``reference`` is the exact normals lit
        with each method's own lighting model (SPEC §3's unless the method brings one).
    renderer : a :class:`~glshade.gpu.renderer.Renderer` (default: the process-wide one).
    vmax : one heat-map scale for every column, in linear intensity (overrides ``scale``).
    scale : ``"column"`` (default: each heat map up to its own largest difference, so a
        method far off, e.g. one with its own lighting model, leaves the others readable),
        ``"robust"`` (each up to its own 99th percentile; the worst 1 % clip) or
        ``"shared"`` (all up to the largest difference shown).
    """
    if scale not in SCALES:
        raise SceneError(f"heat-map scale {scale!r}; use one of {', '.join(SCALES)}")
    from glshade.gpu.defaults import default_renderer

    analytic = all(m.mesh.analytic.get("kind") for m in scene.meshes)
    if methods is None:
        methods = registry.method_names(reference=analytic, builtin=True)
    methods = [registry.check_name(m, "--methods") for m in dict.fromkeys(methods)]
    if against is None:
        against = REFERENCE if analytic else "lee-jen"
    against = registry.check_name(against, "--against")
    r = renderer if renderer is not None else default_renderer()
    refs = {m: registry.reference_for(m) if against == REFERENCE else against for m in methods}
    wanted = dict.fromkeys([*methods, against, *refs.values()])
    images = {m: r.render(scene.with_render(method=m)) for m in wanted}
    diffs, stats = {}, {}
    for m in methods:
        img, ref = images[m], images[refs[m]]
        both = img.mask & ref.mask
        d = np.abs(img.output("color")[..., :3] - ref.output("color")[..., :3]).max(axis=2)
        d = np.where(both, d, 0.0).astype(np.float32)
        diffs[m] = d
        vals = d[both]
        stats[m] = {
            "rmse": float(np.sqrt(np.mean(vals**2))) if vals.size else 0.0,
            "max": float(vals.max()) if vals.size else 0.0,
        }
    scales = _scales(diffs, stats, images, refs, scale, vmax)
    tiles, labels = [], []
    for m in methods:
        tiles.append(images[m].output("color"))
        labels.append(m)
    per_column = vmax is None and scale != "shared"
    for m in methods:
        both = images[m].mask & images[refs[m]].mask
        tiles.append(heatmap(diffs[m], vmax=scales[m], mask=both))
        s = stats[m]
        top = f", 0..{255 * scales[m]:.1f}" if per_column else ""
        labels.append(f"RMSE {255 * s['rmse']:.2f} max {255 * s['max']:.1f}{top} /255")
    clipped = " clipped" if any(s["max"] > scales[m] for m, s in stats.items()) else ""
    # each method against its own model's reference where some bring their own
    own = " (own models)" if any(refs[m] != against for m in methods) else ""
    if per_column:
        which = "99th percentile" if scale == "robust" else "max"
        heat_title = f"|diff| vs {against}{own}, 0..{which} per column{clipped}"
    else:
        shared = 255 * max(scales.values())
        heat_title = f"|diff| vs {against}{own}, 0..{shared:.1f}/255{clipped}"
    rows = [title or "shading", heat_title]
    image = grid(tiles, labels, ncols=len(methods), row_titles=rows)
    return CompareResult(
        images, against, diffs, stats, max(scales.values()), image, scales, references=refs
    )


def _scales(diffs, stats, images, refs, scale: str, vmax: float | None) -> dict[str, float]:
    """Each column's heat-map scale (linear; never 0, so a perfect column stays black)."""
    floor = 1e-6
    if vmax is not None:
        return dict.fromkeys(diffs, vmax)
    if scale == "shared":
        top = max([s["max"] for s in stats.values()] + [floor])
        return dict.fromkeys(diffs, top)
    out = {}
    for m, d in diffs.items():
        vals = d[images[m].mask & images[refs[m]].mask]
        if scale == "robust" and vals.size:
            out[m] = max(float(np.percentile(vals, ROBUST_PERCENTILE)), floor)
        else:
            out[m] = max(stats[m]["max"], floor)
    return out
