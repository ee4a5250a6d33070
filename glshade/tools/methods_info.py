"""What ``glshade info`` says about the shading methods: every registered one, where it
comes from, and the entry points that could not be loaded."""

from __future__ import annotations

from glshade.methods import registry
from glshade.methods.base import NEEDS


def methods_info() -> dict:
    """``{name: {description, origin, glsl, numpy_evaluation, lighting_model, needs}}`` of
    every registered method (``lighting_model``: its name, ``needs``: sorted), plus
    ``"broken entry points"`` (name -> why) when any failed to load."""
    out: dict = {
        m.name: {
            "description": m.description,
            "origin": m.origin,
            "glsl": m.glsl_name,
            "numpy_evaluation": m.evaluate is not None,
            "lighting_model": m.lighting_model.name,
            "needs": sorted(n for n in NEEDS if m.uses(n)),
        }
        for m in registry.all_methods()
    }
    broken = registry.broken_entry_points()
    if broken:
        out["broken entry points"] = broken
    return out


def methods_text() -> str:
    """The methods as lines of text: name, origin, description; notes for what is missing."""
    lines = ["methods:"]
    for m in registry.all_methods():
        note = "" if m.evaluate is not None else " [no numpy evaluation: oracle tests skip it]"
        if not m.lighting_model.stock:
            note += f" [lighting model {m.lighting_model.name}]"
        lines.append(f"  {m.name:14s} {m.origin}: {m.description}{note}")
    for name, why in registry.broken_entry_points().items():
        lines.append(f"  {name:14s} NOT LOADED: {why}")
    return "\n".join(lines)
