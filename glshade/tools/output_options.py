"""The output options of ``glshade render`` and ``glshade batch``: ``--outputs``,
``--normal-space``, ``--depth-scale``, ``--png-compression`` (see
:mod:`glshade.imaging.outputs_io` for the files and encodings)."""

from __future__ import annotations

import argparse


def _scale_or_auto(text: str) -> float | str:
    if text == "auto":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be a number or auto") from None


def add_output_arguments(
    parser: argparse.ArgumentParser, png_compression: bool = True, auto_scale: bool = False
) -> None:
    g = parser.add_argument_group("outputs")
    g.add_argument(
        "--outputs",
        default="color",
        metavar="A,B",
        help="what to write: color, depth, normal, id, triangle, mask, each optionally "
        "NAME:png8|png16|npy (default: color); an .npz output holds them all",
    )
    g.add_argument(
        "--normal-space",
        choices=("world", "camera"),
        default="world",
        help="axes of the normal output (camera: OpenGL camera axes)",
    )
    g.add_argument(
        "--depth-scale",
        type=_scale_or_auto if auto_scale else float,
        default=1000.0,
        metavar="S",
        help="16-bit depth PNG value per world unit (default 1000: millimetres for metres)"
        + (
            "; auto: the largest round scale at which the batch's farthest depth fits, "
            "checked or chosen before the first view"
            if auto_scale
            else ""
        ),
    )
    if png_compression:
        add_png_compression_argument(g)


def add_png_compression_argument(group) -> None:
    """``--png-compression`` (``--png-level``): the zlib level of every PNG a command writes."""
    group.add_argument(
        "--png-compression",
        "--png-level",
        type=int,
        metavar="0-9",
        help="zlib level of every PNG written (--png-level is the same option; default 1: "
        "about a quarter of the time of 6, files 23-50%% larger; 9: the smallest, "
        "several times slower)",
    )


def output_specs(args: argparse.Namespace):
    """The parsed ``--outputs`` (checked before anything renders)."""
    from glshade.imaging.outputs_io import parse_specs
    from glshade.imaging.save import check_compression

    check_compression(getattr(args, "png_compression", None))
    return parse_specs(args.outputs)
