"""glTF 2.0 (``.gltf``, ``.glb``) read by glshade itself, by the specification.

What is read, and how (``docs/files.md`` has the whole list):

- **Nodes** from the default scene's roots (or every root node when there is no scene),
  in one pass over the node tree with an explicit stack: a 700-deep chain costs what 700
  siblings cost. A node that is its own ancestor is refused. ``matrix`` or TRS.
- **Geometry**: triangle, strip and fan primitives (points and lines are skipped and
  listed), ``POSITION``, ``NORMAL``, every ``TEXCOORD_n``, ``COLOR_0`` (float or normalized
  integers, VEC3 or VEC4), indices, sparse accessors, interleaved buffer views.
- **Placement** (glTF 2.0 §3.7.4): a node whose transform has a negative determinant
  (a mirror) reverses its triangles' winding; normals go by the cofactor matrix
  (``det(M) M^-T``) times the determinant's sign, which is the inverse transpose where
  that exists and still a direction where a scale is 0.
- **Materials**: glTF's defaults (``baseColorFactor`` 1, metallic 1, roughness 1); the
  base colour's texture with its sampler, ``texCoord`` and ``KHR_texture_transform``;
  ``alphaMode`` / ``alphaCutoff``; ``emissiveFactor`` and ``emissiveTexture``;
  ``doubleSided`` (one-sided parts are back-face culled, a double-sided one gets a second
  part for its back). Whatever glshade does not model is listed as ignored
  (metallic-roughness, normal and occlusion maps).
- **Lights and cameras**: ``KHR_lights_punctual`` lights and the nodes' cameras, placed by
  their nodes, for a scene that sets none.
- **Memory**: every accessor's and image's *declared* size (an image's from its header) is
  priced against the memory budget before anything is decoded.
- **References**: buffer and image URIs are percent-decoded (``my%20tex.png``) and read
  under :mod:`glshade.meshes.policy` (inside the model's folder unless allowed; a missing
  or broken image drops the texture with a warning, or is an error under ``strict``).
"""

from __future__ import annotations

import base64
import json
import math
import struct
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import glshade.meshes.texture as tex
from glshade.errors import MeshError
from glshade.files import check_budget, read_regular_file
from glshade.meshes.policy import Loader, printable

#: Extensions whose meaning glshade applies (a file may require these).
SUPPORTED_EXTENSIONS = (
    "KHR_texture_transform",
    "KHR_lights_punctual",
    "KHR_mesh_quantization",
    "KHR_materials_emissive_strength",
)

_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_DTYPES = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_NORM = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
#: Bytes one declared accessor element costs to read (the float64 copies glshade makes,
#: with the per-corner arrays it derives), per component.
BYTES_PER_COMPONENT = 24
#: Bytes one declared texel costs (decoded float64 RGBA, and the float32 copies).
BYTES_PER_TEXEL = 64


@dataclass
class GltfFile:
    """What a glTF file holds for glshade.

    Attributes
    ----------
    parts : list of Mesh
        One per triangle primitive of each node that has a mesh.
    lights : list of dict
        ``KHR_lights_punctual`` lights in the world: ``type`` ("directional", "point",
        "spot"), ``color``, ``intensity``, ``position``, ``direction`` (where the light
        travels), and for spots ``inner_angle`` / ``outer_angle`` (degrees).
    cameras : list of dict
        ``projection``, ``eye``, ``target``, ``up``, ``fov`` (vertical, degrees) or
        ``height`` (orthographic), ``near``, ``far`` when given, ``name``.
    notes : list of str
        What the file holds that was skipped (points, lines, unknown extensions).
    """

    parts: list = field(default_factory=list)
    lights: list = field(default_factory=list)
    cameras: list = field(default_factory=list)
    notes: list = field(default_factory=list)


def _split_glb(path: Path, data: bytes) -> tuple[dict, bytes | None]:
    """The JSON document and the BIN chunk of a GLB."""
    if len(data) < 20 or data[:4] != b"glTF":
        raise MeshError(f"{path}: not a GLB file (no 'glTF' magic)")
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2:
        raise MeshError(f"{path}: GLB version {version}; glshade reads glTF 2.0")
    if length > len(data):
        raise MeshError(f"{path}: the GLB header declares {length} bytes, the file has {len(data)}")
    pos, doc, binary = 12, None, None
    while pos + 8 <= length:
        size, kind = struct.unpack_from("<II", data, pos)
        chunk = data[pos + 8 : pos + 8 + size]
        if len(chunk) != size:
            raise MeshError(f"{path}: a GLB chunk of {size} bytes is truncated")
        if kind == 0x4E4F534A:
            doc = _json(path, chunk)
        elif kind == 0x004E4942 and binary is None:
            binary = chunk
        pos += 8 + size + (-size % 4)
    if doc is None:
        raise MeshError(f"{path}: the GLB has no JSON chunk")
    return doc, binary


def _json(path: Path, data: bytes) -> dict:
    try:
        doc = json.loads(data)
    except (ValueError, UnicodeDecodeError) as exc:
        raise MeshError(f"{path}: cannot parse the glTF JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise MeshError(f"{path}: the glTF JSON is not an object")
    return doc


def _list(doc: dict, key: str) -> list:
    value = doc.get(key, [])
    return value if isinstance(value, list) else []


def _get(items: list, index: object, what: str, path: Path) -> dict:
    return items[_index(items, index, what, path)]


def _index(items: list, index: object, what: str, path: Path) -> int:
    """``index`` (a value from the JSON) when it names an object of ``items``; else MeshError."""
    if (
        not isinstance(index, int)
        or not 0 <= index < len(items)
        or not isinstance(items[index], dict)
    ):
        raise MeshError(f"{path}: {what} {index!r} does not exist ({len(items)} defined)")
    return index


class _Reader:
    def __init__(self, path: Path, data: bytes, loader: Loader, budget: int | None) -> None:
        self.path = path
        self.loader = loader
        if path.suffix.lower() == ".glb":
            self.doc, self.binary = _split_glb(path, data)
        else:
            self.doc, self.binary = _json(path, data), None
        version = (
            str(self.doc.get("asset", {}).get("version", "2.0"))
            if isinstance(self.doc.get("asset"), dict)
            else "2.0"
        )
        if not version.startswith("2"):
            raise MeshError(f"{path}: glTF version {version}; glshade reads glTF 2.0")
        required = [
            e for e in _list(self.doc, "extensionsRequired") if e not in SUPPORTED_EXTENSIONS
        ]
        if required:
            raise MeshError(
                f"{path}: the file requires the extension(s) {', '.join(map(str, required))}, "
                f"which glshade does not implement (it does: {', '.join(SUPPORTED_EXTENSIONS)})"
            )
        self.buffers: dict[int, bytes] = {}
        self.images: dict[int, np.ndarray | None] = {}
        self.budget = budget
        self._price()

    # --- memory ----------------------------------------------------------------------------

    def _price(self) -> None:
        """The budget check over the accessors' declared counts, before any decoding."""
        need = 0
        for acc in _list(self.doc, "accessors"):
            if isinstance(acc, dict):
                count = acc.get("count", 0)
                kind = acc.get("type")
                comps = _COMPONENTS.get(kind, 1) if isinstance(kind, str) else 1
                if isinstance(count, int) and count > 0:
                    need += count * comps * BYTES_PER_COMPONENT
        n = len(_list(self.doc, "accessors"))
        check_budget(need, f"{self.path}: {n} accessors' declared elements", MeshError, self.budget)

    # --- buffers -----------------------------------------------------------------------------

    def _uri_bytes(self, uri: str, what: str) -> bytes | None:
        """The bytes a URI names (a data URI, or a file under the policy); None if the
        policy dropped it (lenient)."""
        if uri.startswith("data:"):
            head, _, body = uri.partition(",")
            try:
                if head.endswith(";base64"):
                    return base64.b64decode(body, validate=False)
                return urllib.parse.unquote_to_bytes(body)
            except ValueError as exc:
                self.loader.drop(what, f"bad data URI ({exc})", "dropped")
                return None
        name = urllib.parse.unquote(uri)
        target, why = self.loader.resolve(name)
        if target is None:
            self.loader.drop(f"{what} {printable(uri)}", why, "not read")
            return None
        try:
            return read_regular_file(target, what, MeshError)
        except MeshError as exc:
            reason = str(exc).removeprefix(f"{target}: ")
            self.loader.drop(f"{what} {printable(uri)}", f"{reason} ({target})", "not read")
            return None

    def buffer(self, index: object) -> bytes:
        """The bytes of buffer ``index`` (a value from the JSON), read once."""
        i = _index(_list(self.doc, "buffers"), index, "buffer", self.path)
        if i not in self.buffers:
            buf = _list(self.doc, "buffers")[i]
            uri = buf.get("uri")
            if uri is None:
                if self.binary is None:
                    raise MeshError(f"{self.path}: buffer {index} has no uri and no GLB BIN chunk")
                data = self.binary
            else:
                read = self._uri_bytes(str(uri), "buffer")
                if read is None:  # geometry cannot be replaced: always an error
                    raise MeshError(
                        f"{self.path}: buffer {index} ({printable(str(uri))}) cannot be read"
                    )
                data = read
            length = buf.get("byteLength", len(data))
            if not isinstance(length, int) or len(data) < length:
                raise MeshError(
                    f"{self.path}: buffer {index} declares {length} bytes but holds {len(data)}"
                )
            self.buffers[i] = data
        return self.buffers[i]

    def view(self, index: object) -> tuple[bytes, int, int, int | None]:
        """(buffer bytes, start, length, byteStride) of a bufferView."""
        bv = _get(_list(self.doc, "bufferViews"), index, "bufferView", self.path)
        data = self.buffer(bv.get("buffer"))
        start, length = int(bv.get("byteOffset", 0)), int(bv.get("byteLength", 0))
        if start < 0 or length < 0 or start + length > len(data):
            raise MeshError(
                f"{self.path}: bufferView {index} ({start} + {length} bytes) lies outside its "
                f"buffer of {len(data)} bytes"
            )
        return data, start, length, bv.get("byteStride")

    def accessor(self, index: int) -> np.ndarray:
        """(count, components) float64 (or int64 for indices) of an accessor."""
        acc = _get(_list(self.doc, "accessors"), index, "accessor", self.path)
        what = f"{self.path}: accessor {index}"
        ctype, kind = acc.get("componentType"), acc.get("type")
        count = acc.get("count")
        if (
            ctype not in _DTYPES
            or kind not in _COMPONENTS
            or not isinstance(count, int)
            or count < 0
        ):
            raise MeshError(f"{what}: componentType {ctype!r}, type {kind!r}, count {count!r}")
        comps, dtype = _COMPONENTS[kind], np.dtype(_DTYPES[ctype])
        if "bufferView" in acc:
            data, start, length, stride = self.view(acc["bufferView"])
            offset = int(acc.get("byteOffset", 0))
            elem = comps * dtype.itemsize
            stride = int(stride) if stride else elem
            end = offset + (stride * (count - 1) + elem if count else 0)
            if offset < 0 or end > length:
                raise MeshError(
                    f"{what}: {count} elements of {elem} bytes (stride {stride}) need {end} "
                    f"bytes of a bufferView of {length}"
                )
            raw = np.ndarray((count, comps), dtype, data, start + offset, (stride, dtype.itemsize))
        else:
            raw = np.zeros((count, comps), dtype)
        out = raw.astype(np.float64) if ctype == 5126 else raw.astype(np.int64)
        if acc.get("normalized") and ctype in _NORM:
            out = np.maximum(out / _NORM[ctype], -1.0)
        sparse = acc.get("sparse")
        if isinstance(sparse, dict):
            out = self._sparse(out, sparse, ctype, comps, what)
        return out

    def _sparse(
        self, out: np.ndarray, sparse: dict, ctype: int, comps: int, what: str
    ) -> np.ndarray:
        n = int(sparse.get("count", 0))
        ind, val = sparse.get("indices", {}), sparse.get("values", {})
        idx = self._plain(ind, n, 1, ind.get("componentType"), what).ravel().astype(np.int64)
        values = self._plain(val, n, comps, ctype, what).astype(np.float64)
        if (idx < 0).any() or (idx >= len(out)).any():
            raise MeshError(f"{what}: a sparse index lies outside the accessor's {len(out)}")
        out = out.astype(np.float64).copy()
        out[idx] = values
        return out

    def _plain(self, ref: dict, n: int, comps: int, ctype: object, what: str) -> np.ndarray:
        if ctype not in _DTYPES:
            raise MeshError(f"{what}: sparse componentType {ctype!r}")
        data, start, length, _ = self.view(ref.get("bufferView"))
        dtype = np.dtype(_DTYPES[ctype])
        offset = int(ref.get("byteOffset", 0))
        if offset + n * comps * dtype.itemsize > length:
            raise MeshError(f"{what}: sparse data runs past its bufferView")
        return np.frombuffer(data, dtype, n * comps, start + offset).reshape(n, comps)

    # --- images -------------------------------------------------------------------------------

    def image_bytes(self, index: int) -> bytes | None:
        image = _get(_list(self.doc, "images"), index, "image", self.path)
        if "uri" in image:
            return self._uri_bytes(str(image["uri"]), f"image {index}")
        if "bufferView" in image:
            data, start, length, _ = self.view(image["bufferView"])
            return data[start : start + length]
        self.loader.drop(f"image {index}", "it has neither uri nor bufferView", "no texture")
        return None

    def image(self, index: int, what: str) -> np.ndarray | None:
        """(h, w, 4) float32 of an image, priced from its header before decoding; None if
        it was dropped."""
        if index in self.images:
            return self.images[index]
        data = self.image_bytes(index)
        got = None
        if data is not None:
            size = tex.image_size(data)
            if size is None:
                self.loader.drop(what, "the image cannot be decoded", "the material's colour")
            else:
                check_budget(
                    size[0] * size[1] * BYTES_PER_TEXEL,
                    f"{self.path}: {what} of {size[0]}x{size[1]} texels",
                    MeshError,
                    self.budget,
                )
                try:
                    got = tex.decode_image(data, f"{self.path}: {what}")
                except MeshError as exc:
                    reason = str(exc).split(": cannot decode", 1)[-1]
                    self.loader.drop(what, "cannot decode" + reason, "the material's colour")
        self.images[index] = got
        return got


def _numbers(value: object, n: int) -> list[float] | None:
    """``value`` as n finite floats, or None."""
    if not isinstance(value, (list, tuple)) or len(value) != n:
        return None
    try:
        got = [float(x) for x in value]
    except (TypeError, ValueError):
        return None
    return got if all(math.isfinite(x) for x in got) else None


def _node_matrix(node: dict, path: Path, index: int) -> np.ndarray | None:
    """(4, 4) float64 the node's local transform, None for the identity (no keys)."""
    if "matrix" in node:
        m = _numbers(node["matrix"], 16)
        if m is None:
            raise MeshError(f"{path}: node {index} matrix must be 16 finite numbers")
        return np.array(m).reshape(4, 4).T  # column-major in the file
    if not ("translation" in node or "rotation" in node or "scale" in node):
        return None
    t = _numbers(node.get("translation", (0.0, 0.0, 0.0)), 3)
    q = _numbers(node.get("rotation", (0.0, 0.0, 0.0, 1.0)), 4)
    s = _numbers(node.get("scale", (1.0, 1.0, 1.0)), 3)
    if t is None or q is None or s is None:
        raise MeshError(
            f"{path}: node {index} translation/rotation/scale must be 3/4/3 finite numbers"
        )
    out = np.eye(4)
    out[:3, 3] = t
    norm = math.sqrt(sum(c * c for c in q))
    x, y, z, w = (c / norm for c in q) if norm > 0 else (0.0, 0.0, 0.0, 1.0)
    if (x, y, z) != (0.0, 0.0, 0.0):
        out[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    out[:3, :3] *= s
    return out


def walk_nodes(doc: dict, path: Path) -> list[tuple[int, np.ndarray]]:
    """(node index, (4, 4) world matrix) of every node reached from the scene's roots,
    parents before children, in linear time (an explicit stack, no recursion).

    Raises
    ------
    MeshError
        A child index that does not exist, or a node reached twice (a cycle, or a node
        with two parents, which glTF forbids).
    """
    nodes = _list(doc, "nodes")
    scenes = _list(doc, "scenes")
    if scenes:
        pick = doc.get("scene", 0)
        roots = list(_get(scenes, pick, "scene", path).get("nodes", []))
    else:
        children = {c for n in nodes if isinstance(n, dict) for c in n.get("children", [])}
        roots = [i for i in range(len(nodes)) if i not in children]
    seen: set[int] = set()
    out = []
    stack = [(r, np.eye(4)) for r in reversed(roots)]
    while stack:
        index, parent = stack.pop()
        node = _get(nodes, index, "node", path)
        if index in seen:
            raise MeshError(f"{path}: node {index} is reached twice (a cycle or two parents)")
        seen.add(index)
        local = _node_matrix(node, path, index)
        world = parent if local is None else parent @ local
        out.append((index, world))
        stack.extend((c, world) for c in reversed(node.get("children", [])))
    return out


def read_gltf(path: Path, data: bytes, loader: Loader, budget: int | None = None) -> GltfFile:
    """Read a ``.gltf``/``.glb`` file's bytes (see the module notes).

    Raises
    ------
    MeshError
        Malformed JSON or GLB, an index or a range that does not exist, a required
        extension glshade does not implement, more than the memory budget; under the
        loader's strict policy also an unusable image.
    """
    from glshade.meshes.gltf_parts import lights_and_cameras, node_parts

    reader = _Reader(path, data, loader, budget)
    out = GltfFile()
    nodes = walk_nodes(reader.doc, path)
    labelled = sum(1 for i, _ in nodes if "mesh" in reader.doc["nodes"][i])
    for index, world in nodes:
        node = reader.doc["nodes"][index]
        if "mesh" in node:
            out.parts += node_parts(reader, index, node, world, labelled, out.notes)
    lights_and_cameras(reader.doc, nodes, out)
    return out


__all__ = ["GltfFile", "read_gltf", "walk_nodes"]
