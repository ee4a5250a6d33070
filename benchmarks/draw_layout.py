"""How the draw's data reach the GPU, measured: non-indexed corners against indexed vertices,
and per-triangle data by flat attributes, an RGBA32F texture or a storage buffer.

    .venv/bin/python benchmarks/draw_layout.py                   # bunny x64 and 1M sphere
    .venv/bin/python benchmarks/draw_layout.py --sizes 256 --samples 0 --rounds 3

Raw moderngl on glshade's context, the same shading work in every layout: a Phong-like
fragment stage that lights the interpolated vertex normal and adds a dot product with the
triangle's six per-triangle vec4s (24 floats, the size of walia-singh's one-light record),
so every layout has to deliver the same data to every pixel. Layouts:

``corners+attr``
    glshade's draw: three vertex records per triangle (position, normal), the
    per-triangle record read at the provoking vertex and passed as flat varyings.
``corners+tex``
    the same corners, the per-triangle data fetched per pixel from an RGBA32F texture at
    ``gl_PrimitiveID`` (isolates the fetch from the indexing).
``indexed+tex``, ``indexed+ssbo``
    one vertex per unique vertex and an index buffer; the per-triangle data per pixel at
    ``gl_PrimitiveID`` from the texture or a shader storage buffer (moderngl has no
    buffer textures, ``samplerBuffer``; the 2D texture is glshade's own per-pixel path).
``indexed+none``, ``corners+none``
    the normal only, no per-triangle data (Phong's case).
``floor``, ``raster``
    the floor: the same indexed geometry with a pass-through fragment stage (one constant
    colour), and the raster alone (colour writes off, depth only).

Each layout is timed as the median of ``--rounds`` rounds of ``--frames`` frames (each
ending in ``glFinish``), the layouts interleaved within a round; the figures are ms per
frame and the ratio to ``corners+attr`` of the same case. Meshes: the shipped bunny
subdivided three times (235 136 triangles; trimesh's ``subdivide``) and a UV sphere of
1 000 x 501 (1 000 000 triangles; ``--segments``), seen whole by a perspective camera.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
N4 = 6  # per-triangle vec4s

_VS_CORNERS = """
#version 430
uniform mat4 u_mvp;
in vec3 in_position;
in vec3 in_normal;
out vec3 v_normal;
#ifdef ATTR
in vec4 in_tri[6];
flat out vec4 v_tri[6];
#endif
void main() {
    gl_Position = u_mvp * vec4(in_position, 1.0);
    v_normal = in_normal;
#ifdef ATTR
    for (int k = 0; k < 6; ++k) v_tri[k] = in_tri[k];
#endif
}
"""

_FS = """
#version 430
in vec3 v_normal;
out vec4 f_color;
uniform vec3 u_light;
#ifdef ATTR
flat in vec4 v_tri[6];
vec4 tri(int k) { return v_tri[k]; }
#elif defined TEX
uniform sampler2D u_tri;
vec4 tri(int k) {
    int i = gl_PrimitiveID * 6 + k;
    return texelFetch(u_tri, ivec2(i % 4096, i / 4096), 0);
}
#elif defined SSBO
layout(std430, binding = 0) readonly buffer Tri { vec4 tri_data[]; };
vec4 tri(int k) { return tri_data[gl_PrimitiveID * 6 + k]; }
#endif
void main() {
#ifdef FLOOR
    f_color = vec4(1.0);
    return;
#else
    vec3 n = normalize(v_normal);
    float d = max(dot(n, u_light), 0.0);
    float s = pow(max(dot(n, normalize(u_light + vec3(0, 0, 1))), 0.0), 16.0);
#if defined ATTR || defined TEX || defined SSBO
    vec4 acc = vec4(0.0);
    for (int k = 0; k < 6; ++k) acc += tri(k) * (float(k) + 1.0);
    d += 1e-3 * dot(acc, vec4(n, 1.0));
#endif
    f_color = vec4(vec3(0.1 + 0.7 * d + 0.3 * s), 1.0);
#endif
}
"""


def bunny_x64():
    import trimesh

    tm = trimesh.load(ROOT / "examples" / "bunny.obj", force="mesh", process=False)
    for _ in range(3):
        tm = tm.subdivide()
    return np.asarray(tm.vertices), np.asarray(tm.faces), "bunny x64"


def sphere(segments: int = 1000):
    """A UV sphere of ``segments`` x ``segments // 2 + 1`` (1 000: 1M triangles)."""
    from glshade.meshes import builtin

    m = builtin("sphere", segments=segments, rings=segments // 2 + 1)
    return np.asarray(m.vertices), np.asarray(m.faces), f"sphere {len(m.faces) / 1e6:.2f}M"


def vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)


def mvp(v: np.ndarray) -> np.ndarray:
    """A perspective camera framing the mesh's bounding sphere (40 degrees)."""
    c = (v.min(0) + v.max(0)) / 2
    r = float(np.linalg.norm(v - c, axis=1).max())
    dist = r / np.sin(np.radians(20)) / 0.9
    eye = c + np.array([0.3, 0.4, 1.0]) / np.linalg.norm([0.3, 0.4, 1.0]) * dist
    fwd = (c - eye) / dist
    right = np.cross(fwd, [0, 1, 0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, up, -fwd
    view[:3, 3] = -view[:3, :3] @ eye
    near, far = dist - r * 1.1, dist + r * 1.1
    t = 1 / np.tan(np.radians(20))
    proj = np.zeros((4, 4))
    proj[0, 0] = proj[1, 1] = t
    proj[2, 2] = -(far + near) / (far - near)
    proj[2, 3] = -2 * far * near / (far - near)
    proj[3, 2] = -1
    return (proj @ view).astype(np.float32)


class Case:
    """The GL objects of one mesh, every layout's vertex array over them."""

    def __init__(self, ctx, v: np.ndarray, f: np.ndarray) -> None:
        self.ctx = ctx
        m = len(f)
        n = vertex_normals(v, f)
        rng = np.random.default_rng(0)
        tri = rng.random((m, 4 * N4), dtype=np.float32)
        corners = np.concatenate([v[f], n[f]], axis=2).astype(np.float32)  # (m, 3, 6)
        verts = np.concatenate([v, n], axis=1).astype(np.float32)
        # glshade's records: R words a triangle, vertex stride R/3, read at vertex 3t
        rec = np.zeros((m + 1, 24), np.float32)
        rec[:m] = tri
        self.m = m
        self.bytes = {
            "corners+attr": corners.nbytes + rec.nbytes,
            "corners+none": corners.nbytes,
            "indexed": verts.nbytes + 12 * m,
            "indexed+tri": verts.nbytes + 12 * m + tri.nbytes,
        }
        self.vbo_c = ctx.buffer(corners)
        self.vbo_r = ctx.buffer(rec)
        self.vbo_v = ctx.buffer(verts)
        self.ibo = ctx.buffer(f.astype(np.uint32))
        self.tbuf = ctx.buffer(tri)
        rows = -(-m * N4 // 4096)
        texels = np.zeros((rows * 4096, 4), np.float32)
        texels[: m * N4] = tri.reshape(-1, 4)
        self.tex = ctx.texture((4096, rows), 4, texels, dtype="f4")
        self.tex.filter = (ctx.NEAREST, ctx.NEAREST)
        self.u_mvp = mvp(v)
        self.progs: dict[str, object] = {}
        self.vaos: dict[str, object] = {}

    def program(self, defines: tuple[str, ...]):
        key = ",".join(defines)
        if key not in self.progs:
            head = "".join(f"#define {d}\n" for d in defines)

            def src(s: str) -> str:
                lines = s.strip().split("\n")
                return "\n".join([lines[0], head, *lines[1:]])

            p = self.ctx.program(vertex_shader=src(_VS_CORNERS), fragment_shader=src(_FS))
            p["u_mvp"].write(self.u_mvp.T.tobytes())
            if "u_light" in p:
                p["u_light"].value = (0.48, 0.6, 0.64)
            self.progs[key] = p
        return self.progs[key]

    def vao(self, layout: str):
        if layout in self.vaos:
            return self.vaos[layout]
        ctx = self.ctx
        geom, data = layout.split("+")
        defines = {"attr": ("ATTR",), "tex": ("TEX",), "ssbo": ("SSBO",), "none": ()}
        d = defines.get(data, ("FLOOR",))
        prog = self.program(d)
        if geom == "corners":
            vao = ctx.vertex_array(prog, [(self.vbo_c, "3f 3f", "in_position", "in_normal")])
            if data == "attr":
                loc = prog["in_tri"].location
                for k in range(N4):
                    vao.bind(loc + k, "f", self.vbo_r, "4f", offset=16 * k, stride=32)
        else:
            names = ["in_position"] + (["in_normal"] if "in_normal" in prog else [])
            fmt = "3f 3f" if len(names) == 2 else "3f 12x"
            vao = ctx.vertex_array(prog, [(self.vbo_v, fmt, *names)], index_buffer=self.ibo)
        self.vaos[layout] = (vao, prog, data)
        return self.vaos[layout]

    def draw(self, layout: str) -> None:
        vao, prog, data = self.vao(layout)
        if data == "tex":
            self.tex.use(0)
        elif data == "ssbo":
            self.tbuf.bind_to_storage_buffer(0)
        if layout == "raster":
            self.ctx.fbo.color_mask = (False, False, False, False)
        vao.render(vertices=3 * self.m)
        if layout == "raster":
            self.ctx.fbo.color_mask = (True, True, True, True)


LAYOUTS = (
    "corners+attr",
    "corners+tex",
    "indexed+tex",
    "indexed+ssbo",
    "corners+none",
    "indexed+none",
    "indexed+floor",
    "indexed+raster",
)


#: glshade's own ways for the per-triangle data (variant overrides)
GLSHADE_WAYS = {
    "attributes": {"texture": False},
    "texture-pixel": {"texture": True, "vertex_fetch": False},
}


def glshade_part(args, meshes) -> None:
    """glshade's renderer, per method and case: the per-triangle data as flat attributes
    (the provoking vertex's record) or fetched per pixel from the texture at
    ``gl_PrimitiveID``, interleaved; and the fragment floor of the same draw."""
    import glshade
    from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh
    from glshade.meshes.mesh import Mesh

    print()
    print("glshade's draw, per-triangle data as attributes or fetched per pixel:")
    print("| mesh | size | MSAA | method | attributes ms | texture-pixel ms | ratio | floor ms |")
    print("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: |")
    light = (Light(direction=(-1.0, -1.0, -1.0)),)
    cam = Camera("perspective", eye=(0.6, 0.8, 2.6), fov=40.0)
    with glshade.Renderer() as r:
        for v, f, label in meshes:
            mesh = Mesh(v, f, name=label)
            for size in (int(s) for s in args.sizes.split(",")):
                for samples in (int(s) for s in args.samples.split(",")):
                    for method in args.methods.split(","):
                        settings = RenderSettings(method=method, size=(size, size), samples=samples)
                        scene = Scene(
                            (SceneMesh(mesh, material=Material(shininess=20)),),
                            light,
                            cam,
                            settings,
                        )
                        ps = [r.prepare(scene, variant_overrides=o) for o in GLSHADE_WAYS.values()]
                        try:
                            kinds = [(p, None) for p in ps] + [(ps[0], "fragment")]
                            for p, k in kinds:
                                r.draw(p, floor=k)
                            ts: list[list[float]] = [[] for _ in kinds]
                            for rnd in range(args.rounds):
                                order = list(enumerate(kinds))
                                for i, (p, k) in order if rnd % 2 == 0 else order[::-1]:
                                    t = time.perf_counter()
                                    r.draw(p, frames=args.frames, floor=k)
                                    ts[i].append((time.perf_counter() - t) / args.frames * 1e3)
                        finally:
                            for p in ps:
                                p.release()
                        a, b, fl = (statistics.median(t) for t in ts)
                        print(
                            f"| {label} | {size} | {samples} | {method} | {a:.1f} | {b:.1f} | "
                            f"{b / a:.2f} | {fl:.1f} |",
                            flush=True,
                        )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="256,1024")
    ap.add_argument("--samples", default="0,4")
    ap.add_argument("--meshes", default="bunny,sphere")
    ap.add_argument("--segments", type=int, default=1000, help="the sphere's (default 1000)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument(
        "--part",
        choices=("raw", "glshade", "both"),
        default="both",
        help="raw moderngl layouts, glshade's own two ways, or both (default)",
    )
    ap.add_argument("--methods", default="walia-singh,lee-jen", help="for --part glshade")
    args = ap.parse_args(argv)
    import moderngl

    from glshade.gpu.context import create_context

    meshes = [
        bunny_x64() if name == "bunny" else sphere(args.segments) for name in args.meshes.split(",")
    ]
    if args.part == "glshade":
        glshade_part(args, meshes)
        return 0
    gc = create_context()
    ctx = gc.ctx
    print(f"renderer: {ctx.info['GL_RENDERER']} ({gc.backend}), GL {ctx.version_code}")
    print("| mesh | size | MSAA | layout | ms/frame (min-max) | vs corners+attr | upload MiB |")
    print("| --- | ---: | ---: | --- | ---: | ---: | ---: |")
    for v, f, label in meshes:
        case = Case(ctx, v, f)
        for size in (int(s) for s in args.sizes.split(",")):
            for samples in (int(s) for s in args.samples.split(",")):
                colour = ctx.renderbuffer((size, size), 4, samples=samples, dtype="f4")
                depth = ctx.depth_renderbuffer((size, size), samples=samples)
                fbo = ctx.framebuffer([colour], depth)
                fbo.use()
                ctx.viewport = (0, 0, size, size)
                ctx.enable(moderngl.DEPTH_TEST)
                times: dict[str, list[float]] = {lay: [] for lay in LAYOUTS}
                for lay in LAYOUTS:  # warm-up, compile
                    case.draw(lay)
                ctx.finish()
                for r in range(args.rounds):
                    order = LAYOUTS if r % 2 == 0 else LAYOUTS[::-1]
                    for lay in order:
                        t = time.perf_counter()
                        for _ in range(args.frames):
                            fbo.clear(0, 0, 0, 1, depth=1.0)
                            case.draw(lay)
                        ctx.finish()
                        times[lay].append((time.perf_counter() - t) / args.frames * 1e3)
                base = statistics.median(times["corners+attr"])
                for lay in LAYOUTS:
                    ts = times[lay]
                    med = statistics.median(ts)
                    key = {
                        "corners+attr": "corners+attr",
                        "corners+tex": "corners+none",
                        "corners+none": "corners+none",
                    }.get(lay, "indexed+tri" if lay.endswith(("tex", "ssbo")) else "indexed")
                    if lay == "corners+tex":
                        mib = (case.bytes["corners+none"] + case.m * 16 * N4) / 2**20
                    else:
                        mib = case.bytes[key] / 2**20
                    print(
                        f"| {label} | {size} | {samples} | {lay} | {med:.1f} ({min(ts):.1f}-"
                        f"{max(ts):.1f}) | {med / base:.2f} | {mib:.0f} |",
                        flush=True,
                    )
                fbo.release()
                colour.release()
                depth.release()
    if args.part == "both":
        glshade_part(args, meshes)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
