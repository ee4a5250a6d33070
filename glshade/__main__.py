"""``python -m glshade`` runs the command line."""

import sys

from glshade.tools.cli import main

sys.exit(main())
