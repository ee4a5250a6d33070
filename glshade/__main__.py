"""``python -m glshade`` runs the command line."""

from glshade.tools.cli import run

run()
