"""Text for ``glshade render --explain``: what a render compiled in and what it skipped."""

from __future__ import annotations

#: How each colour read-back (glshade.gpu.readback.COLOR_READS) is described.
READBACK_TEXT = {
    "float": "colour as float RGBA (16 B/px), encoded on the CPU when written",
    "srgb8": "colour as 8-bit sRGB RGBA (4 B/px), encoded on the GPU by table",
    "linear8": "colour as 8-bit linear RGBA (4 B/px), encoded on the GPU by table",
}


def explain_text(info: dict) -> str:
    lines = [
        f"backend {info['backend']} ({info['renderer']}), method {info['method']}, "
        f"{info['size'][0]}x{info['size'][1]}, samples {info['samples']}"
    ]
    for d in info["draws"]:
        lines.append(f"mesh {d['mesh']}: {d['triangles']} triangles")
        lines.append("  compiled in: " + "; ".join(d["effects"]))
        rep = d.get("mesh_report")
        if rep:
            lines.append(f"  normals: {rep['normals']}; winding {rep['orient']}")
            if rep["used"]:
                lines.append("  from the file, used: " + ", ".join(rep["used"]))
            if rep["ignored"]:
                lines.append("  from the file, ignored: " + ", ".join(rep["ignored"]))
        if "faces" in d:
            said = "back faces culled" if d["faces"][0] == "back" else "all drawn"
            lines.append(f"  faces: {said} ({d['faces'][1]})")
        defs = " ".join(k if v is True else f"{k}={v}" for k, v in sorted(d["defines"].items()))
        lines.append(f"  defines: {defs}")
        layout = d["bytes_per_triangle"]
        total = sum(layout.values())
        lines.append(
            "  upload: "
            + ", ".join(f"{k} {v} B" for k, v in layout.items())
            + f" = {total} B per triangle"
        )
        stats = d.get("culled_triangles") or {}
        for key, label in (("diffuse_culled", "diffuse"), ("highlight_culled", "highlight")):
            if key in stats:
                shares = ", ".join(f"light {i}: {100 * s:.1f}%" for i, s in enumerate(stats[key]))
                lines.append(f"  triangles culled ({label}): {shares}")
    for sh in info.get("shadows", ()):
        said = "shadow map made" if sh["map"] else "no shadow map"
        lines.append(f"light {sh['light']} ({sh['type']}): {said}: {sh['reason']}")
    readback = info.get("readback")
    if readback:
        lines.append("read-back: " + READBACK_TEXT.get(readback, readback))
    px = info.get("pixels")
    if px:
        lines.append(f"shaded pixels: {px['covered']}")
        for key, label in (("diffuse_culled", "diffuse"), ("highlight_culled", "highlight")):
            if px.get(key):
                shares = ", ".join(f"light {i}: {100 * s:.1f}%" for i, s in enumerate(px[key]))
                lines.append(f"  pixels culled ({label}): {shares}")
    lines.append(
        f"setup {1000 * info['setup_seconds']:.2f} ms, total {1000 * info['total_seconds']:.2f} ms"
    )
    return "\n".join(lines)
