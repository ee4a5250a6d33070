#!/usr/bin/env bash
# The peer renderers benchmarks/peers.py compares glshade with, in their own virtual
# environment (.venv-peers), so their pins never touch glshade's .venv:
#   pyrender 0.1.45 with the PyOpenGL 3.1.0 it pins (run with PYOPENGL_PLATFORM=egl),
#   PyVista 0.49 (VTK's wheel falls back to EGL/OSMesa off screen by itself).
# Safe to run again. PYTHON=python3.11 picks the interpreter.
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-python3}
[ -x .venv-peers/bin/python ] || "$python" -m venv .venv-peers
.venv-peers/bin/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
.venv-peers/bin/python -m pip install -q "pyrender==0.1.45" "PyOpenGL==3.1.0" "pyvista>=0.49,<0.50" \
    "numpy<2.3" trimesh
echo "peers-setup: ready ($(.venv-peers/bin/python -c 'import pyrender, pyvista, vtk; print("pyrender", pyrender.__version__, "pyvista", pyvista.__version__, "vtk", vtk.__version__)'))" >&2
