"""A non-editable install finds its shaders (they live in the top-level shaders/ folder)."""

import subprocess
import sys
import zipfile

import pytest
from helpers import ROOT


@pytest.mark.slow
def test_wheel_ships_the_shaders_and_an_installed_copy_reads_them(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "-q",
            "-w",
            str(wheels),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = wheels.glob("glshade-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for glsl in ("shade.glsl", "lighting.glsl", "biquad.glsl"):
        assert f"glshade/glsl/{glsl}" in names
    # every subpackage, the bench's among them (a fresh install runs `glshade bench`)
    for module in ("tools/bench/measure.py", "tools/bench/html.py", "methods/pn_triangles.py"):
        assert f"glshade/{module}" in names, module
    assert "glshade/py.typed" in names  # PEP 561: users' type checkers read the annotations
    assert "glshade/tools/bench/__init__.py" in names  # ``glshade bench`` from a wheel
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "-q",
            "--target",
            str(target),
            str(wheel),
        ],
        check=True,
        capture_output=True,
    )
    code = (
        "import glshade, glshade.glsl, glshade.gpu.shaders as s; "
        f"assert glshade.glsl.__file__.startswith({str(target)!r}), glshade.glsl.__file__; "
        f"assert glshade.__file__.startswith({str(target)!r}), glshade.__file__; "
        "src = s.program_sources('shade.glsl', {'METHOD_PHONG': True, 'N_DIR': 1}); "
        "print(len(src['fragment_shader']))"
    )
    # -S: no .pth files, so the checkout's editable install cannot shadow the copy under
    # test; the venv's site-packages still provides numpy and friends, after it.
    import sysconfig

    path = f"{target}:{sysconfig.get_paths()['purelib']}"
    out = subprocess.run(
        [sys.executable, "-S", "-c", code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": path},
    )
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) > 1000
