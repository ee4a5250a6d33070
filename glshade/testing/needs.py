"""What a test module needs beyond glshade, found when it is collected: ``ssim=`` needs
scikit-image (the extra ``glshade[ssim]``)."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

#: the helpers whose ``ssim=`` keyword needs scikit-image
SSIM_HELPERS = ("assert_image_close", "assert_matches_golden", "glshade_golden")


def has_skimage() -> bool:
    """Whether scikit-image can be imported (without importing it)."""
    try:
        return importlib.util.find_spec("skimage") is not None
    except (ImportError, ValueError):  # ValueError: sys.modules["skimage"] is None
        return False


def ssim_lines(source: str) -> list[int]:
    """Lines of ``source`` that call one of :data:`SSIM_HELPERS` with ``ssim=``."""
    if "ssim" not in source:
        return []
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return []  # pytest reports the module's own error
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not any(k.arg == "ssim" for k in node.keywords):
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
        if name in SSIM_HELPERS:
            out.append(node.lineno)
    return sorted(out)


def ssim_without_skimage(path: Path) -> str | None:
    """The collection error of a module that uses ``ssim=`` where scikit-image is
    missing, or None."""
    try:
        lines = ssim_lines(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or has_skimage():
        return None
    where = ", ".join(f"{path.name}:{n}" for n in lines)
    return (
        f"glshade: {where} compares with ssim=, which needs scikit-image; "
        "install it with: pip install 'glshade[ssim]'"
    )
