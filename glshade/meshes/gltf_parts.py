"""glTF nodes into :class:`~glshade.meshes.mesh.Mesh` parts, and the file's lights and
cameras (the reader itself is :mod:`glshade.meshes.gltf`)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

import glshade.meshes.texture as tex
from glshade.errors import MeshError
from glshade.meshes.mesh import Mesh
from glshade.meshes.policy import printable

_MODES = {0: "points", 1: "lines", 2: "line loops", 3: "line strips"}


def cofactor(a: np.ndarray) -> np.ndarray:
    """(3, 3) float64 the cofactor matrix ``det(a) a^-T`` of a (3, 3) matrix, defined (and
    a direction map) also where ``a`` is singular."""
    c0, c1, c2 = a[:, 0], a[:, 1], a[:, 2]
    return np.column_stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)])


def _faces(mode: int, idx: np.ndarray) -> np.ndarray:
    """(m, 3) int64 triangles of a triangle list, strip or fan index sequence."""
    if mode == 4:
        return idx[: len(idx) // 3 * 3].reshape(-1, 3)
    k = np.arange(max(len(idx) - 2, 0))
    if mode == 5:  # strip: every other triangle flipped to keep the winding
        even = k % 2 == 0
        a = np.where(even, idx[k], idx[k + 1])
        b = np.where(even, idx[k + 1], idx[k])
        return np.column_stack([a, b, idx[k + 2]])
    return np.column_stack([np.full(len(k), idx[0] if len(idx) else 0), idx[k + 1], idx[k + 2]])


def _texture(
    reader,
    info: dict,
    attrs: dict,
    used: list,
    ignored: list,
    what: str,
    role: str = "baseColorTexture",
):
    """(texture (h, w, 4), sampler, uv (n, 2) in glshade's frame or None) of a material's
    texture ``role`` (``baseColorTexture``, ``emissiveTexture``); texture None where it
    was dropped."""
    doc, path = reader.doc, reader.path
    textures = doc.get("textures", [])
    index = info.get("index")
    if not isinstance(index, int) or not 0 <= index < len(textures):
        raise MeshError(f"{path}: {what}: texture {index!r} does not exist")
    t = textures[index]
    transform = (info.get("extensions") or {}).get("KHR_texture_transform")
    coord = int(info.get("texCoord", 0))
    if isinstance(transform, dict) and "texCoord" in transform:
        coord = int(transform["texCoord"])
    key = f"TEXCOORD_{coord}"
    if key not in attrs:
        ignored.append(f"{role} (no {key})")
        return None, None, None
    uv = reader.accessor(attrs[key])[:, :2].astype(np.float64)
    if isinstance(transform, dict):
        uv = tex.apply_uv_transform(uv, tex.texture_transform(transform))
        used.append("KHR_texture_transform")
    uv = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])  # glTF's v points down
    sampler_index = t.get("sampler")
    samplers = doc.get("samplers", [])
    sampler = tex.gltf_sampler(
        samplers[sampler_index]
        if isinstance(sampler_index, int) and sampler_index < len(samplers)
        else None
    )
    source = t.get("source")
    if source is None:  # EXT_texture_webp, KHR_texture_basisu: their source
        for ext in (t.get("extensions") or {}).values():
            if isinstance(ext, dict) and "source" in ext:
                source = ext["source"]
    image = None if source is None else reader.image(source, f"{what}: image {source}")
    if image is None:
        ignored.append(f"{role} (image unusable: the material's colour is used)")
        return None, None, uv
    used += [role, "texture coordinates", f"sampler ({sampler.describe()}, {key})"]
    return image, sampler, uv


def _emissive_texture(reader, mat: dict, attrs: dict, used: list, ignored: list, what, out):
    """``emissiveTexture`` into ``out`` (Mesh keywords): its image (RGB) and sampler,
    sampled at the base colour's texture coordinates, which it shares or, where the
    material has no base-colour texture, provides (the base colour is then a 1x1 white
    texture, which changes nothing)."""
    info = mat["emissiveTexture"]
    if not isinstance(info, dict):
        return
    if not any(out.get("emissive", ())):
        ignored.append("emissiveTexture (emissiveFactor is black: nothing is emitted)")
        return
    image, sampler, uv = _texture(reader, info, attrs, used, ignored, what, "emissiveTexture")
    if image is None:
        return
    if out["texture"] is None:
        out.update(texture=np.ones((1, 1, 3), np.float32), sampler=tex.Sampler(), uvs=uv)
    elif not np.array_equal(uv, out["uvs"]):
        used.remove("emissiveTexture")
        ignored.append(
            "emissiveTexture (its texture coordinates differ from the base colour's, which "
            "glshade's one set of coordinates carries)"
        )
        return
    out.update(emissive_texture=image[..., :3], emissive_sampler=sampler)


def _material(reader, prim: dict, attrs: dict, what: str) -> dict:
    """What a primitive's material sets: Mesh keywords and the report lists."""
    doc, path = reader.doc, reader.path
    used: list[str] = []
    ignored: list[str] = []
    index = prim.get("material")
    mats = doc.get("materials", [])
    mat = {}
    if index is not None:
        if not isinstance(index, int) or not 0 <= index < len(mats):
            raise MeshError(f"{path}: {what}: material {index!r} does not exist")
        mat = mats[index]
    pbr = mat.get("pbrMetallicRoughness") or {}
    factor = np.asarray(pbr.get("baseColorFactor", (1.0, 1.0, 1.0, 1.0)), dtype=np.float64)
    if factor.shape != (4,) or not np.isfinite(factor).all():
        raise MeshError(f"{path}: {what}: baseColorFactor must be 4 numbers")
    factor = np.clip(factor, 0.0, 1.0)
    given = "baseColorFactor" in pbr
    used.append("baseColorFactor" if given else "baseColorFactor (glTF default 1)")
    out: dict = {"material": {"color": tuple(float(x) for x in factor[:3])}}
    image = sampler = uv = None
    if isinstance(pbr.get("baseColorTexture"), dict):
        image, sampler, uv = _texture(reader, pbr["baseColorTexture"], attrs, used, ignored, what)
    elif "TEXCOORD_0" in attrs:
        raw = reader.accessor(attrs["TEXCOORD_0"])[:, :2].astype(np.float64)
        uv = np.column_stack([raw[:, 0], 1.0 - raw[:, 1]])
    metallic = pbr.get("metallicFactor", 1.0)
    rough = pbr.get("roughnessFactor", 1.0)
    ignored.append(f"metallicFactor {metallic}" + ("" if "metallicFactor" in pbr else " (default)"))
    ignored.append(f"roughnessFactor {rough}" + ("" if "roughnessFactor" in pbr else " (default)"))
    for key in ("metallicRoughnessTexture",):
        if key in pbr:
            ignored.append(key)
    for key in ("normalTexture", "occlusionTexture"):
        if key in mat:
            ignored.append(key)
    emissive = np.asarray(mat.get("emissiveFactor", (0.0, 0.0, 0.0)), dtype=np.float64)
    if emissive.shape != (3,) or not np.isfinite(emissive).all():
        raise MeshError(f"{path}: {what}: emissiveFactor must be 3 numbers")
    strength = ((mat.get("extensions") or {}).get("KHR_materials_emissive_strength") or {}).get(
        "emissiveStrength", 1.0
    )
    emissive = np.clip(emissive, 0.0, None) * float(strength)
    if emissive.any():
        out["emissive"] = tuple(float(x) for x in emissive)
        used.append(f"emissiveFactor {out['emissive']}")
    out["cull"] = "back"  # one-sided (glTF 3.9.5); a double-sided mesh adds its back part
    if mat.get("doubleSided") is True:
        used.append("doubleSided (back faces: a second part, winding and normals reversed)")
    else:
        used.append("doubleSided false (back faces culled)")
    for ext in sorted(set(mat.get("extensions") or {}) - {"KHR_materials_emissive_strength"}):
        ignored.append(f"material extension {printable(str(ext))}")
    mode = mat.get("alphaMode", "OPAQUE")
    if mode not in ("OPAQUE", "MASK", "BLEND"):
        raise MeshError(f"{path}: {what}: alphaMode {mode!r} is not OPAQUE, MASK or BLEND")
    out["alpha"] = float(factor[3])
    if mode == "MASK":
        cutoff = float(mat.get("alphaCutoff", 0.5))
        if not 0.0 <= cutoff <= 1.0:
            raise MeshError(f"{path}: {what}: alphaCutoff {cutoff} is outside [0, 1]")
        out["alpha_mode"], out["alpha_cutoff"] = "MASK", cutoff
        used.append(f"alphaMode MASK (cutoff {cutoff})")
    elif mode == "BLEND":
        out["alpha_mode"] = "BLEND"
        used.append("alphaMode BLEND (drawn after the opaque meshes, back to front)")
    if image is not None and mode == "OPAQUE":
        image = image[..., :3]
    out.update(texture=image, sampler=sampler, uvs=uv, used=used, ignored=ignored)
    if "emissiveTexture" in mat:
        _emissive_texture(reader, mat, attrs, used, ignored, what, out)
    return out


def node_parts(
    reader, index: int, node: dict, world: np.ndarray, labelled: int, notes: list
) -> list[Mesh]:
    """The Mesh of each triangle primitive of the node ``index`` placed by ``world``."""
    doc, path = reader.doc, reader.path
    meshes = doc.get("meshes", [])
    mi = node["mesh"]
    if not isinstance(mi, int) or not 0 <= mi < len(meshes) or not isinstance(meshes[mi], dict):
        raise MeshError(f"{path}: node {index}: mesh {mi!r} does not exist ({len(meshes)} defined)")
    name = printable(str(node.get("name") or meshes[mi].get("name") or f"node{index}"))
    a = world[:3, :3]
    det = float(np.linalg.det(a))
    if det == 0.0 or not math.isfinite(det):
        notes.append(f"node {name}: its transform has a zero scale (nothing to draw)")
        return []
    prims = meshes[mi].get("primitives", [])
    parts = []
    for k, prim in enumerate(prims):
        what = f"node {name} primitive {k}"
        mode = prim.get("mode", 4)
        if mode in _MODES:
            notes.append(f"{what}: {_MODES[mode]} (nothing to shade)")
            continue
        if mode not in (4, 5, 6):
            raise MeshError(f"{path}: {what}: mode {mode!r} is not a glTF primitive mode")
        attrs = prim.get("attributes") or {}
        if "POSITION" not in attrs:
            notes.append(f"{what}: no POSITION")
            continue
        v = reader.accessor(attrs["POSITION"])[:, :3]
        idx = (
            reader.accessor(prim["indices"]).ravel().astype(np.int64)
            if "indices" in prim
            else np.arange(len(v), dtype=np.int64)
        )
        faces = _faces(mode, idx)
        if len(faces) == 0:
            continue
        m = _material(reader, prim, attrs, what)
        used, ignored = m.pop("used"), m.pop("ignored")
        normals = reader.accessor(attrs["NORMAL"])[:, :3] if "NORMAL" in attrs else None
        if normals is not None:
            used.insert(0, "vertex normals")
        colors = None
        if "COLOR_0" in attrs:
            c = reader.accessor(attrs["COLOR_0"]).astype(np.float64)
            colors = np.clip(c[:, :3], 0.0, 1.0)  # linear, kept as floats
            used.append("vertex colours (COLOR_0)")
            if c.shape[1] == 4 and (c[:, 3] < 1.0).any():
                ignored.append("COLOR_0 alpha")
        for key in sorted(attrs):
            if key.startswith(("TANGENT", "JOINTS", "WEIGHTS")) or key == "COLOR_1":
                ignored.append(key)
        if prim.get("targets"):
            ignored.append("morph targets")
        if not np.allclose(world, np.eye(4), rtol=0.0, atol=0.0):
            used.append("node transform")
            v = v @ a.T + world[:3, 3]
            if normals is not None:
                normals = normals @ (cofactor(a) * math.copysign(1.0, det)).T
        if det < 0.0:
            faces = faces[:, ::-1]
            used.append("mirrored node transform (winding reversed, glTF 2.0 3.7.4)")
        if normals is not None:
            length = np.linalg.norm(normals, axis=1, keepdims=True)
            normals = np.where(length > 0.0, normals / np.where(length > 0.0, length, 1.0), 0.0)
        label = path.stem if labelled == 1 and len(prims) == 1 else f"{path.stem}:{name}"
        if len(prims) > 1:
            label += f"/{k}"
        report = {"used": used, "ignored": ignored}
        try:
            front = Mesh(
                v,
                faces,
                name=label,
                normals=normals,
                colors=colors,
                source=str(path),
                report=report,
                **m,
            )
        except MeshError as exc:
            raise MeshError(f"{path}: {exc}") from None
        parts.append(front)
        if _double_sided(reader.doc, prim):
            parts.append(back_faces(front))
    return parts


def _double_sided(doc: dict, prim: dict) -> bool:
    index = prim.get("material")
    mats = doc.get("materials", [])
    return isinstance(index, int) and mats[index].get("doubleSided") is True


def back_faces(mesh: Mesh) -> Mesh:
    """The back of a double-sided mesh as a part of its own: the same triangles with
    their winding and normals reversed, back-face culled like the front. Drawn beside
    the front part, each pixel shows the side that faces the camera, lit by that side's
    normal (glTF 2.0 3.9.5), for every method alike: the methods that light per vertex or
    per triangle (gouraud, walia-singh's control values) compute with the reversed
    normals as they do with any others."""
    normals = None if mesh.normals is None else -mesh.normals
    report = {
        "used": [*mesh.report.get("used", ()), "the back faces of a double-sided material"],
        "ignored": list(mesh.report.get("ignored", ())),
    }
    return replace(
        mesh,
        faces=mesh.faces[:, ::-1].copy(),
        normals=normals,
        name=f"{mesh.name} (back)",
        report=report,
    )


def _unit(v: np.ndarray) -> tuple[float, ...]:
    n = float(np.linalg.norm(v))
    return tuple(float(x) for x in (v / n if n > 0 else (0.0, 0.0, -1.0)))


def lights_and_cameras(doc: dict, nodes: list, out) -> None:
    """Fill ``out.lights`` and ``out.cameras`` from the nodes that carry them."""
    ext = (doc.get("extensions") or {}).get("KHR_lights_punctual") or {}
    lights = ext.get("lights", []) if isinstance(ext, dict) else []
    cameras = doc.get("cameras", [])
    for index, world in nodes:
        node = doc["nodes"][index]
        if "camera" not in node and "extensions" not in node:
            continue
        pos = tuple(float(x) for x in world[:3, 3])
        forward = _unit(-world[:3, 2])
        ref = ((node.get("extensions") or {}).get("KHR_lights_punctual") or {}).get("light")
        if isinstance(ref, int) and 0 <= ref < len(lights) and isinstance(lights[ref], dict):
            li = lights[ref]
            kind = li.get("type")
            if kind not in ("directional", "point", "spot"):
                out.notes.append(f"light {ref}: type {kind!r} is not a KHR_lights_punctual type")
                continue
            got = {
                "type": kind,
                "color": tuple(float(x) for x in li.get("color", (1.0, 1.0, 1.0))),
                "intensity": float(li.get("intensity", 1.0)),
                "name": printable(str(li.get("name", f"light{ref}"))),
            }
            if kind != "directional":
                got["position"] = pos
            if kind != "point":
                got["direction"] = forward
            if kind == "spot":
                spot = li.get("spot") or {}
                got["inner_angle"] = math.degrees(float(spot.get("innerConeAngle", 0.0)))
                got["outer_angle"] = math.degrees(float(spot.get("outerConeAngle", math.pi / 4)))
            if "range" in li:
                got["range"] = float(li["range"])
            out.lights.append(got)
        ci = node.get("camera")
        if isinstance(ci, int) and 0 <= ci < len(cameras) and isinstance(cameras[ci], dict):
            cam = cameras[ci]
            eye = np.asarray(pos)
            got = {
                "name": printable(str(cam.get("name", f"camera{ci}"))),
                "eye": pos,
                "target": tuple(float(x) for x in eye + np.asarray(forward)),
                "up": _unit(world[:3, 1]),
            }
            if cam.get("type") == "orthographic":
                ortho = cam.get("orthographic") or {}
                got.update(projection="orthographic", height=2.0 * float(ortho.get("ymag", 1.0)))
                near, far = ortho.get("znear"), ortho.get("zfar")
            else:
                persp = cam.get("perspective") or {}
                got.update(
                    projection="perspective", fov=math.degrees(float(persp.get("yfov", 0.8)))
                )
                near, far = persp.get("znear"), persp.get("zfar")
            if near is not None:
                got["near"] = float(near)
            if far is not None:
                got["far"] = float(far)
            out.cameras.append(got)
