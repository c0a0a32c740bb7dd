"""pytest, run with a bpy module's Python (4.5 LTS, 5.x): installs the extension zip into a
fresh profile and runs every operator on the bundled triceratops and on real meshes from
../shared/data (blender_run.py, one subprocess with its own HOME per mesh).

    target/bpyenv/bin/python -m pytest -q blender_addon/tests/test_in_blender.py
"""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

bpy = pytest.importorskip("bpy")

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data"
ZIP = Path(os.environ.get("SLICEKIT_ADDON_ZIP", ROOT / "blender_addon" / "dist" / "slicekit-0.1.0-linux-x64.zip"))
MESHES = {
    "triceratops": ROOT / "rust-core" / "assets" / "triceratops.off",
    "psb-1-human": DATA / "psb" / "off" / "1.off",
    "psb-121-octopus": DATA / "psb" / "off" / "121.off",
}


@pytest.mark.parametrize("name", list(MESHES))
def test_every_operator(name, tmp_path):
    mesh = MESHES[name]
    if not mesh.exists():
        pytest.skip(f"SKIP: {mesh} missing")
    assert ZIP.exists(), f"{ZIP} missing: python3 blender_addon/build.py"
    env = dict(os.environ, HOME=tempfile.mkdtemp())
    out = subprocess.run(
        [sys.executable, str(ROOT / "blender_addon" / "tests" / "blender_run.py"), str(ZIP), str(mesh), str(tmp_path)],
        capture_output=True, text=True, env=env, timeout=1200, check=False,
    )
    print(out.stdout[-3000:])
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert f"{bpy.app.version_string}): " in out.stdout and " 0 failed" in out.stdout
