#!/usr/bin/env bash
# Set up glshade on a fresh Debian/Ubuntu machine: the headless GL libraries (Mesa EGL with
# llvmpipe, and OSMesa) when missing, then a virtual environment in .venv with glshade and
# its test tools installed. Safe to run again; it only installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6)
missing=()
if command -v dpkg >/dev/null 2>&1; then
    for pkg in "${packages[@]}"; do
        dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
    done
fi
if [ ${#missing[@]} -gt 0 ]; then
    sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    echo "setup: installing ${missing[*]}" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
        "${missing[@]}" >/dev/null
fi

python=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    if ! "$python" -m venv .venv 2>/dev/null; then
        echo "setup: $python -m venv failed; installing python3-venv" >&2
        sudo=""
        [ "$(id -u)" -ne 0 ] && sudo="sudo"
        $sudo apt-get install -y -qq python3-venv >/dev/null
        "$python" -m venv .venv
    fi
fi
.venv/bin/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
.venv/bin/python -m pip install -q -e ".[test]"
# the editable checkout's bytecode, written now: where PYTHONDONTWRITEBYTECODE is set (CI
# sandboxes) Python would otherwise compile every glshade module again in every process
.venv/bin/python -m compileall -q glshade shaders >/dev/null || true
echo "setup: ready ($(.venv/bin/python -c 'import glshade; print("glshade", glshade.__version__)'))" >&2
