"""Batch planning: the command line's inputs as :class:`Source` objects, and every sweep
point (method, light set, view) of every source as one :class:`Job` with its output name.

Pure: nothing here renders or touches GL; the parent process plans, the workers
(:mod:`glshade.tools.batch.workers`) render.
"""

from __future__ import annotations

import argparse
import glob
import hashlib
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from glshade.errors import SceneError

if TYPE_CHECKING:
    from glshade.scene.poses import Pose

MESH_EXTENSIONS = ("obj", "ply", "stl", "off", "glb", "gltf")
SCENE_EXTENSIONS = ("toml",)
FORMATS = ("png", "npy", "npz")
LIGHT_FRAMES = ("camera", "world")
MANIFEST = "manifest.jsonl"
_GLOB_CHARS = set("*?[")


# --- what to render ----------------------------------------------------------------------


@dataclass(frozen=True)
class Source:
    """One input: a mesh file, a scene file, a builtin mesh, or an input that is bad.

    ``kind`` is ``"mesh"``, ``"scene"``, ``"builtin"`` or ``"invalid"`` (then ``error`` says
    why and nothing is rendered). ``spec`` is what the user wrote (or the file a directory
    or glob expanded to); ``path`` is absolute for files.
    """

    kind: str
    spec: str
    stem: str
    path: str | None = None
    builtin: str | None = None
    params: tuple[tuple[str, object], ...] = ()
    error: str | None = None


@dataclass(frozen=True)
class Job:
    """One output image: a source and the sweep point (method, light set, view)."""

    source: Source
    output: str
    method: str | None = None
    lights: tuple | None = None  # tuple[Light, ...] replacing the input's lights
    light_set: int | None = None
    light_spec: str | None = None
    view: int | None = None
    views: int | None = None
    elevation: float | None = None
    light_frame: str = "world"
    size: tuple[int, int] | None = None
    samples: int | None = None
    controls: str | None = None  # render.controls (None: the input's own)
    cull: str | None = None  # render.cull (None: the input's own)
    encoding: str = "srgb"
    view_mode: str | None = None  # "turntable" | "sphere" | "poses" when ``view`` is set
    band: tuple[float, float] | None = None  # sphere views: elevations (degrees)
    pose: Pose | None = None  # the frame of a --poses view
    compression: int | None = None  # PNG zlib level (None: save.DEFAULT_COMPRESSION)
    outputs: tuple = (("color", None),)  # (name, format) specs (glshade.imaging.outputs_io)
    normal_space: str = "world"
    depth_scale: float | str = 1000.0  # "auto" until the runner settles it
    intrinsics: tuple[float, float, float, float] | None = None  # --intrinsics fx,fy,cx,cy
    shadows: bool = False  # --shadows: every light casts shadows
    shadow_map_size: int | None = None  # --shadow-map-size (None: the input's own)
    ground: bool = False  # --ground: a plane under the scene that receives shadows

    @property
    def params(self) -> dict:
        """The sweep point, as it goes into the manifest."""
        p: dict = {}
        if self.method is not None:
            p["method"] = self.method
        if self.light_set is not None:
            p["light_set"] = self.light_set
            p["lights"] = self.light_spec
        if self.view is not None:
            p["view"] = self.view
            p["views"] = self.views
            if self.view_mode == "sphere":
                assert self.band is not None, "a sphere view has its elevation band"
                p["sphere"] = list(self.band)
            elif self.view_mode == "poses":
                assert self.pose is not None, "a poses view has its pose"
                p["pose"] = self.pose.file_path
            else:
                assert self.views is not None, "a turntable view knows how many views there are"
                p["azimuth"] = 360.0 * self.view / self.views
            if self.view_mode != "poses":
                p["light_frame"] = self.light_frame
        if self.elevation is not None:
            p["elevation"] = self.elevation
        if self.size is not None:
            p["size"] = list(self.size)
        if self.samples is not None:
            p["samples"] = self.samples
        if self.controls is not None:
            p["controls"] = self.controls
        if self.cull is not None:
            p["cull"] = self.cull
        if self.intrinsics is not None:
            p["intrinsics"] = list(self.intrinsics)
        if self.shadows:
            p["shadows"] = True
        if self.shadow_map_size is not None:
            p["shadow_map_size"] = self.shadow_map_size
        if self.ground:
            p["ground"] = True
        return p

    @property
    def files(self) -> dict:
        """{output name: (path, format)} of every file this job writes
        (:func:`glshade.imaging.outputs_io.files`)."""
        from glshade.imaging.outputs_io import files

        return files(self.output, self.outputs)

    @property
    def done_file(self) -> str:
        """The file whose presence means the job is finished: the one written last (the
        colour when there is one; writes are atomic)."""
        try:
            plan = self.files
        except SceneError:
            return self.output
        order = sorted(plan, key=lambda n: n == "color")  # the order write_outputs keeps
        return str(plan[order[-1]][0]) if order else self.output

    @property
    def fingerprint(self) -> dict:
        """What makes this job's files what they are (the manifest keeps it, and a resumed
        run compares it): input, sweep point, camera of a pose, outputs and encodings."""
        import json
        from dataclasses import asdict

        d: dict = {
            "input": self.source.spec,
            "params": self.params,
            "outputs": [list(o) for o in self.outputs],
            "encoding": self.encoding,
            "normal_space": self.normal_space,
            "depth_scale": self.depth_scale,
        }
        if self.pose is not None:
            d["camera"] = asdict(self.pose.camera)
            d["size"] = list(self.pose.size)
        return json.loads(json.dumps(d))  # tuples as lists: as it reads back


def _is_glob(text: str) -> bool:
    return any(c in _GLOB_CHARS for c in text)


def _parse_builtin(spec: str) -> Source:
    """``builtin:NAME`` or ``builtin:NAME:key=value,key=value``."""
    from glshade.meshes.builtins import builtin_parameters

    body = spec[len("builtin:") :]
    name, _, rest = body.partition(":")
    params: list[tuple[str, object]] = []
    try:
        builtin_parameters(name)  # unknown name -> SceneError listing the builtins
        for item in filter(None, (s.strip() for s in rest.split(","))):
            key, sep, value = item.partition("=")
            if not sep or not key:
                raise SceneError(f"parameter {item!r} must be key=value, e.g. segments=17")
            params.append((key, _number_or_text(value)))
        stem = name + "".join(f"_{k}{v}" for k, v in params)
        return Source("builtin", spec, stem, builtin=name, params=tuple(params))
    except SceneError as exc:
        return Source("invalid", spec, _slug(body) or "builtin", error=str(exc))


def _number_or_text(value: str) -> object:
    for cast in (int, float):
        try:
            return cast(value)
        except ValueError:
            pass
    return value


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in text)
    return keep.strip("._") or "input"


def _file_source(path: Path, spec: str) -> Source:
    ext = path.suffix.lower().lstrip(".")
    kind = "scene" if ext in SCENE_EXTENSIONS else "mesh"
    try:
        full = str(path.resolve())
    except (OSError, RuntimeError):  # a symbolic link loop: the loader says so
        full = os.path.abspath(path)
    return Source(kind, spec, _slug(path.stem), path=full)


def _wanted(path: Path) -> bool:
    return path.is_file() and path.suffix.lower().lstrip(".") in (
        *MESH_EXTENSIONS,
        *SCENE_EXTENSIONS,
    )


def expand_inputs(specs: Iterable[str], recursive: bool = False) -> list[Source]:
    """Turn the command line's inputs into sources, in order.

    Parameters
    ----------
    specs : iterable of str
        Each a mesh file, a scene ``.toml``, a directory (its mesh and scene files, sorted;
        ``recursive`` descends), a glob (``"meshes/**/*.obj"``, sorted matches) or
        ``builtin:NAME[:key=value,...]``.
    recursive : bool
        Whether directories are searched below their top level.

    Returns
    -------
    list of Source
        An input that names nothing (a missing file, an empty directory, a glob without
        matches, an unknown builtin) becomes one ``"invalid"`` source carrying the reason,
        so it is reported in the manifest rather than stopping the run.
    """
    out: list[Source] = []
    for spec in specs:
        if spec.startswith("builtin:"):
            out.append(_parse_builtin(spec))
            continue
        path = Path(spec).expanduser()
        if path.is_dir():
            pattern = "**/*" if recursive else "*"
            files = sorted(p for p in path.glob(pattern) if _wanted(p))
            if not files:
                allowed = ", ".join("." + e for e in (*MESH_EXTENSIONS, *SCENE_EXTENSIONS))
                out.append(
                    Source(
                        "invalid",
                        spec,
                        _slug(path.name),
                        error=f"{spec}: no mesh or scene files ({allowed}) in this directory",
                    )
                )
            out.extend(_file_source(p, str(p)) for p in files)
        elif path.exists() or os.path.lexists(path):  # a broken link or loop: said on load
            out.append(_file_source(path, spec))
        elif _is_glob(spec):
            matches = sorted(Path(m) for m in glob.glob(os.path.expanduser(spec), recursive=True))
            files = [m for m in matches if m.is_file()]
            if not files:
                out.append(
                    Source("invalid", spec, "glob", error=f"{spec}: the pattern matches no files")
                )
            out.extend(_file_source(p, str(p)) for p in files)
        else:
            out.append(Source("invalid", spec, _slug(path.stem), error=f"{spec}: no such file"))
    return out


def parse_light_set(text: str) -> tuple:
    """``LIGHT[+LIGHT...]``, each ``directional:X,Y,Z[:I]``, ``point:X,Y,Z[:I]`` or
    ``spot:X,Y,Z:DX,DY,DZ:INNER,OUTER[:I]`` (the syntax of ``glshade render --light``) ->
    tuple of Light."""
    from glshade.tools.args import parse_light

    lights = []
    for part in text.split("+"):
        try:
            lights.append(parse_light(part.strip()))
        except argparse.ArgumentTypeError as exc:
            raise SceneError(f"--lights {text!r}: {exc}") from None
    return tuple(lights)


def view_digits(count: int) -> int:
    """Digits of a view's number in its file name (``_v007``): three, or as many as the
    last view's number needs, so that the names of every view of a run sort in order."""
    return max(3, len(str(max(0, count - 1))))


def plan(
    sources: Sequence[Source],
    out_dir: str | os.PathLike,
    *,
    methods: Sequence[str] | None = None,
    light_sets: Sequence[str] | None = None,
    turntable: int | None = None,
    elevation: float | None = None,
    light_frame: str = "world",
    size: tuple[int, int] | None = None,
    samples: int | None = None,
    controls: str | None = None,
    cull: str | None = None,
    fmt: str = "png",
    encoding: str = "srgb",
    views: int | None = None,
    band: tuple[float, float] = (-90.0, 90.0),
    poses: str | os.PathLike | None = None,
    compression: int | None = None,
    outputs: str | Sequence[str] | None = None,
    normal_space: str = "world",
    depth_scale: float | str = 1000.0,
    intrinsics: Sequence[float] | None = None,
    shadows: bool = False,
    shadow_map_size: int | None = None,
    ground: bool = False,
) -> list[Job]:
    """Every (source, method, light set, view) combination as a :class:`Job`.

    ``None`` options keep what the input has (a scene file's method, lights, size,
    samples; for meshes the :class:`~glshade.scene.model.RenderSettings` defaults and the
    default light). Jobs of one source are adjacent (a worker loads it once).

    The views are one of: ``turntable`` (N azimuths about the camera's up axis),
    ``views`` (N views spread evenly over the sphere around the camera's target, or over
    the band of elevations ``band``, :func:`glshade.scene.camera.sphere_views`), or the
    frames of a ``transforms.json`` (``poses``: each frame's camera, size and — when the
    file recorded them and no ``light_sets`` are given — lights).

    Raises
    ------
    SceneError
        An unknown method, format or light frame, a bad light set, ``turntable < 1``,
        ``views < 1``, a bad band, more than one kind of views, a poses file that cannot be
        read (:class:`~glshade.scene.poses.PosesError`).
    """
    from glshade.scene.model import ALL_METHODS, RenderSettings

    for m in methods or ():
        if m not in ALL_METHODS:
            raise SceneError(
                f"--methods: {m!r} is not a method; use some of: {', '.join(ALL_METHODS)}"
            )
    if fmt not in FORMATS:
        raise SceneError(f"--format {fmt!r} is not allowed; use one of: {', '.join(FORMATS)}")
    if light_frame not in LIGHT_FRAMES:
        raise SceneError(
            f"--light-frame {light_frame!r} is not allowed; use one of: {', '.join(LIGHT_FRAMES)}"
        )
    if turntable is not None and (isinstance(turntable, bool) or int(turntable) < 1):
        raise SceneError(f"--turntable {turntable!r} must be a whole number of views >= 1")
    kinds = [
        n
        for n, v in (("--turntable", turntable), ("--views", views), ("--poses", poses))
        if v is not None
    ]
    if len(kinds) > 1:
        raise SceneError(f"{' and '.join(kinds)} exclude each other; give one kind of views")
    if views is not None:
        if isinstance(views, bool) or not isinstance(views, int) or views < 1:
            raise SceneError(f"--views {views!r} must be a whole number of views >= 1")
        lo, hi = (float(x) for x in band)
        if not -90.0 <= lo <= hi <= 90.0:
            raise SceneError(
                f"--elevation-band {lo:g},{hi:g} must satisfy -90 <= low <= high <= 90"
            )
        if lo == hi and abs(lo) == 90.0:
            raise SceneError(
                f"--elevation-band {lo:g},{hi:g} puts every view at the pole, looking along "
                "the up axis (no view direction across it); give a band of some width, "
                f"e.g. {'60,90' if lo > 0 else '-90,-60'}"
            )
        band = (lo, hi)
    from glshade.imaging.save import check_compression

    compression = check_compression(compression)
    from glshade.imaging.outputs_io import parse_specs

    specs = parse_specs(outputs)
    if normal_space not in ("world", "camera"):
        raise SceneError(f"--normal-space {normal_space!r}: use world or camera")
    if depth_scale != "auto" and (
        isinstance(depth_scale, (bool, str)) or not float(depth_scale) > 0
    ):
        raise SceneError(f"--depth-scale {depth_scale!r} must be a positive number or auto")
    if intrinsics is not None:
        if poses is not None:
            raise SceneError(
                "--intrinsics with --poses: the poses file gives each frame's fl_x, fl_y, "
                "cx, cy; edit it instead"
            )
        from glshade.scene.model import Camera

        intrinsics = tuple(float(v) for v in intrinsics)
        if len(intrinsics) != 4:
            raise SceneError(f"--intrinsics {intrinsics!r} must be four numbers fx,fy,cx,cy")
        fx, fy, cx, cy = intrinsics
        try:  # checked once, here
            Camera(fov=None, fx=fx, fy=fy, cx=cx, cy=cy)
        except SceneError as exc:
            raise SceneError(f"--intrinsics: {exc}") from None
    if elevation is not None and (views is not None or poses is not None):
        raise SceneError("--elevation applies to --turntable; for --views use --elevation-band")
    pose_list = None
    if poses is not None:
        from glshade.scene.poses import read_transforms

        pose_list = read_transforms(poses)
    if elevation is not None and not -90.0 < float(elevation) < 90.0:
        raise SceneError(f"--elevation {elevation!r} must be between -90 and 90 degrees")
    if shadow_map_size is not None:  # validate once, here
        RenderSettings(shadow_map_size=shadow_map_size)
    if size is not None or samples is not None or controls is not None or cull is not None:
        RenderSettings(  # validate once, here
            size=size or (1, 1),
            samples=samples if samples is not None else 0,
            controls=controls if controls is not None else "cpu",
            cull=cull if cull is not None else "none",
        )
    parsed = [parse_light_set(s) for s in light_sets] if light_sets else None
    if methods and len(set(methods)) < len(methods):
        twice = next(m for m in methods if methods.count(m) > 1)
        raise SceneError(f"--methods lists {twice!r} twice (two jobs would write one file)")
    out = Path(out_dir).resolve()
    count = turntable or views or (len(pose_list) if pose_list else None)  # views a source
    digits = view_digits(count or 0)
    mode = "turntable" if turntable else "sphere" if views else "poses" if poses else None
    suffixes = [
        (f"_{method}" if method is not None else "")
        + (f"_l{k}" if k is not None else "")
        + (f"_v{view:0{digits}d}" if view is not None else "")
        for method in methods or (None,)
        for k in (range(len(parsed)) if parsed else (None,))
        for view in (range(turntable) if turntable else (None,))
    ]
    stems = output_stems([src.stem for src in sources], suffixes, f".{fmt}", _name_max(out))
    jobs: list[Job] = []
    for src, stem in zip(sources, stems, strict=True):
        for method in methods or (None,):
            for k, lights in enumerate(parsed) if parsed else ((None, None),):
                for view in range(count) if count else (None,):
                    pose = pose_list[view] if pose_list and view is not None else None
                    name = stem
                    if method is not None:
                        name += f"_{method}"
                    if k is not None:
                        name += f"_l{k}"
                    if view is not None:
                        name += f"_v{view:0{digits}d}"
                    jobs.append(
                        Job(
                            src,
                            str(out / f"{name}.{fmt}"),
                            method=method,
                            lights=lights,
                            light_set=k,
                            light_spec=light_sets[k]
                            if light_sets is not None and k is not None
                            else None,
                            view=view,
                            views=count if view is not None else None,
                            elevation=float(elevation) if elevation is not None else None,
                            light_frame=light_frame,
                            size=(size[0], size[1])
                            if size is not None
                            else (pose.size if pose is not None else None),
                            samples=samples
                            if samples is not None or pose is None
                            else pose.samples,
                            controls=controls,
                            cull=cull,
                            encoding=encoding,
                            view_mode=mode,
                            band=band if mode == "sphere" else None,
                            pose=pose,
                            compression=compression,
                            outputs=specs,
                            normal_space=normal_space,
                            shadows=shadows,
                            shadow_map_size=shadow_map_size,
                            ground=ground,
                            depth_scale=depth_scale
                            if depth_scale == "auto"
                            else float(depth_scale),
                            intrinsics=intrinsics,
                        )
                    )
    if len({j.output for j in jobs}) < len(jobs):  # output_stems makes this impossible
        raise SceneError("two jobs of this batch would write the same output file")
    if poses is not None:
        _keep_input(Path(poses), out, jobs)
    return jobs


def _keep_input(poses: Path, out: Path, jobs: Sequence[Job]) -> None:
    """Refuse a run that would overwrite its own ``--poses`` file with a different one: the
    file may be rewritten only where it is this job's own (every frame glshade's, naming
    the colour file this run writes for it)."""
    from glshade.scene.poses import TRANSFORMS

    try:
        same = poses.resolve() == (out / TRANSFORMS).resolve()
    except OSError:
        return
    if not same:
        return
    views = [(j, j.pose) for j in jobs if j.pose is not None]
    if not views:
        return
    mine = all(
        pose.file_path == os.path.relpath(j.output, out) and pose.samples is not None
        for j, pose in views
    )
    if not mine:
        raise SceneError(
            f"--poses {poses} is the transforms.json this run would write into -o {out}, "
            "and its frames are not this run's images: write into another folder (-o) so "
            "that the input stays as it is"
        )


def _name_max(folder: Path) -> int:
    """The longest file name (bytes) the file system of ``folder`` (or its nearest existing
    parent) takes; 255 where it cannot be asked."""
    for p in (folder, *folder.parents):
        try:
            return int(os.pathconf(p, "PC_NAME_MAX"))
        except (OSError, ValueError, AttributeError):
            continue
    return 255


def _fits(stem: str, budget: int) -> str:
    """``stem`` cut (at a character) to ``budget`` bytes with a short hash of the whole
    stem appended, so two long stems that share their start stay apart."""
    if len(os.fsencode(stem)) <= budget:
        return stem
    tag = "~" + hashlib.sha1(os.fsencode(stem)).hexdigest()[:8]
    cut = stem
    while cut and len(os.fsencode(cut + tag)) > budget:
        cut = cut[:-1]
    return cut + tag


def output_stems(
    stems: Sequence[str], suffixes: Sequence[str], ext: str, name_max: int = 255
) -> list[str]:
    """One output stem per source such that no two outputs of the batch share a name.

    Every output is ``stem + suffix + ext`` for each of ``suffixes``. A source keeps its
    own stem unless an earlier source took it (or any of its outputs' names); it then gets
    the first free ``stem-2``, ``stem-3``, ..., free meaning that none of its outputs'
    names is taken by any other source, including a source whose own name ends in ``-2``.
    Names are compared case-folded (case-insensitive file systems), and a stem is cut to
    fit ``name_max`` bytes with its longest suffix and a de-duplication tag.

    Returns
    -------
    list of str
        The stems, in the order of ``stems``.
    """
    longest = max((len(os.fsencode(s + ext)) for s in suffixes), default=len(ext))
    budget = max(16, name_max - longest - 8)  # 8: room for "-NNN" and more
    base = [_fits(s, budget) for s in stems]
    taken: set[str] = set()

    def names(stem: str) -> set[str]:
        return {(stem + s + ext).casefold() for s in suffixes}

    final: list[str | None] = [None] * len(base)
    for i, stem in enumerate(base):  # first pass: every source that can keep its name
        mine = names(stem)
        if not mine & taken:
            taken |= mine
            final[i] = stem
    for i, stem in enumerate(base):  # then the repeats, numbered from 2
        if final[i] is not None:
            continue
        n = 2
        while names(f"{stem}-{n}") & taken:
            n += 1
        taken |= names(f"{stem}-{n}")
        final[i] = f"{stem}-{n}"
    return [s for s in final if s is not None]
