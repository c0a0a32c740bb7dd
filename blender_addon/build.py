#!/usr/bin/env python3
"""Builds the SliceKit Blender add-on and its Python wheel.

    python3 blender_addon/build.py            # portable core (glibc ≤ 2.28) via cargo-zigbuild
    python3 blender_addon/build.py --native   # the host's cargo build (this machine's glibc only)

Writes into blender_addon/dist/:
    slicekit-<version>-py3-none-manylinux_2_28_x86_64.whl   the bpy-free ``slicekit`` package with
                                                             libslicekit.so (one wheel for Python 3.11 and 3.13)
    slicekit-<version>-linux-x64.zip                         the Blender 4.2+ extension (the wheel under wheels/)
    slicekit-<version>-legacy.zip                            the same add-on as a legacy add-on for Blender 3.4+
    addon/slicekit_addon/                                    the legacy add-on unpacked (cli.py --addon-dir)

The portable build installs ziglang and cargo-zigbuild into target/zigenv (PyPI wheels) and links
against glibc 2.28, the baseline of Blender's official builds and of the bpy wheels; the build fails
if any symbol needs a newer glibc. The extension zip is made by Blender's own ``blender_ext.py``
(from the bpy wheel in target/bpyenv, or $BLENDER_EXT).
"""

import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TARGET_TRIPLE = "x86_64-unknown-linux-gnu"
GLIBC = (2, 28)
PLATFORM_TAG = "manylinux_2_28_x86_64"


def run(cmd, **kw):
    print("+", " ".join(map(str, cmd)), flush=True)
    subprocess.run([str(c) for c in cmd], check=True, **kw)


def version():
    text = (HERE / "slicekit_addon" / "blender_manifest.toml").read_text()
    return re.search(r'^version = "([^"]+)"', text, re.M).group(1)


def venv_with(path, packages):
    """A venv at `path` with `packages` installed (reused when present)."""
    py = path / "bin" / "python"
    if not py.exists():
        run([sys.executable, "-m", "venv", path])
    run([py, "-m", "pip", "install", "-q", "--disable-pip-version-check", *packages])
    return py


def build_core(native):
    """Builds libslicekit.so and returns its path."""
    if native:
        run(["cargo", "build", "--release", "-q", "-p", "slicekit-ffi"], cwd=ROOT)
        return ROOT / "target" / "release" / "libslicekit.so"
    zigenv = ROOT / "target" / "zigenv"
    venv_with(zigenv, ["ziglang", "cargo-zigbuild"])
    env = dict(os.environ, PATH=f"{zigenv / 'bin'}:{os.environ['PATH']}")
    target = f"{TARGET_TRIPLE}.{GLIBC[0]}.{GLIBC[1]}"
    run(["cargo", "zigbuild", "--release", "-q", "-p", "slicekit-ffi", "--target", target], cwd=ROOT, env=env)
    so = ROOT / "target" / TARGET_TRIPLE / "release" / "libslicekit.so"
    need = max_glibc(so)
    if need > GLIBC:
        sys.exit(f"build.py: {so} needs glibc {need[0]}.{need[1]} > {GLIBC[0]}.{GLIBC[1]}")
    print(f"build.py: {so.relative_to(ROOT)} needs glibc {need[0]}.{need[1]} at most", flush=True)
    return so


def max_glibc(so):
    """The highest GLIBC_x.y symbol version `so` references."""
    out = subprocess.run(["objdump", "-T", str(so)], check=True, capture_output=True, text=True).stdout
    versions = {tuple(map(int, m)) for m in re.findall(r"GLIBC_(\d+)\.(\d+)", out)}
    return max(versions) if versions else (0, 0)


def strip(so):
    """A copy without debug info (the release profile keeps line tables for backtraces)."""
    out = ROOT / "target" / "blender-lib" / "libslicekit.so"
    out.parent.mkdir(parents=True, exist_ok=True)
    run(["objcopy", "--strip-debug", so, out])
    return out


def build_wheel(so, ver, dist):
    """The platform wheel: the ``slicekit`` package with the library in slicekit/_lib/."""
    wheelenv = ROOT / "target" / "zigenv"
    py = venv_with(wheelenv, ["wheel"])
    with tempfile.TemporaryDirectory() as tmp:
        unpacked = Path(tmp) / f"slicekit-{ver}"
        pkg = unpacked / "slicekit"
        (pkg / "_lib").mkdir(parents=True)
        for f in (HERE / "python" / "slicekit").glob("*.py"):
            shutil.copy2(f, pkg / f.name)
        shutil.copy2(so, pkg / "_lib" / "libslicekit.so")
        info = unpacked / f"slicekit-{ver}.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(
            "Metadata-Version: 2.1\n"
            "Name: slicekit\n"
            f"Version: {ver}\n"
            "Summary: Slice-driven shape analysis (MSP, SDF, segmentation, skeleton, simplification) over the SliceKit C ABI\n"
            "License: MIT OR Apache-2.0\n"
            "Requires-Python: >=3.8\n"
            "Requires-Dist: numpy>=1.21\n"
        )
        # One wheel for every CPython 3: ctypes, no extension module.
        (info / "WHEEL").write_text(
            f"Wheel-Version: 1.0\nGenerator: slicekit build.py\nRoot-Is-Purelib: false\nTag: py3-none-{PLATFORM_TAG}\n"
        )
        run([py, "-m", "wheel", "pack", "--dest-dir", dist, unpacked])
    whl = dist / f"slicekit-{ver}-py3-none-{PLATFORM_TAG}.whl"
    assert whl.exists(), whl
    return whl


def stage_addon(stage, bundled_so=None):
    """The add-on's files in `stage`; with `bundled_so`, the ``slicekit`` package inside it (legacy)."""
    stage.mkdir(parents=True)
    for f in (HERE / "slicekit_addon").glob("*.py"):
        shutil.copy2(f, stage / f.name)
    if bundled_so is not None:
        (stage / "slicekit" / "_lib").mkdir(parents=True)
        for f in (HERE / "python" / "slicekit").glob("*.py"):
            shutil.copy2(f, stage / "slicekit" / f.name)
        shutil.copy2(bundled_so, stage / "slicekit" / "_lib" / "libslicekit.so")


def find_blender_ext():
    env = os.environ.get("BLENDER_EXT")
    if env:
        return Path(env)
    hits = sorted(glob.glob(str(ROOT / "target" / "bpyenv" / "lib" / "python3.*" / "site-packages" / "bpy" / "*" / "scripts" / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py")))
    return Path(hits[-1]) if hits else None


def build_extension(whl, ver, dist):
    ext = find_blender_ext()
    if ext is None or not ext.exists():
        print("build.py: blender_ext.py not found (pip install 'bpy==4.5.*' into target/bpyenv, or set BLENDER_EXT); "
              "extension zip not built", file=sys.stderr)
        return None
    with tempfile.TemporaryDirectory() as tmp:
        stage = Path(tmp) / "slicekit_addon"
        stage_addon(stage)
        (stage / "wheels").mkdir()
        shutil.copy2(whl, stage / "wheels" / whl.name)
        manifest = (HERE / "slicekit_addon" / "blender_manifest.toml").read_text()
        manifest = manifest.replace("\n[build]", f'\nwheels = ["./wheels/{whl.name}"]\n\n[build]', 1)
        (stage / "blender_manifest.toml").write_text(manifest)
        out = Path(tmp) / "out"
        out.mkdir()
        run([sys.executable, ext, "build", "--source-dir", stage, "--output-dir", out], stdout=subprocess.DEVNULL)
        built = list(out.glob("*.zip"))
        assert len(built) == 1, built
        final = dist / f"slicekit-{ver}-linux-x64.zip"
        shutil.move(built[0], final)
    return final


def build_legacy(so, ver, dist):
    """The legacy add-on, also left unpacked in dist/addon/ (for `cli.py --addon-dir`)."""
    parent = dist / "addon"
    stage = parent / "slicekit_addon"
    stage_addon(stage, bundled_so=so)
    final = dist / f"slicekit-{ver}-legacy.zip"
    with zipfile.ZipFile(final, "w", zipfile.ZIP_DEFLATED) as z:
        for p in sorted(stage.rglob("*")):
            if p.is_file():
                z.write(p, p.relative_to(parent))
    return final


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--native", action="store_true", help="use the host's cargo build (not portable to older glibc)")
    args = ap.parse_args()
    ver = version()
    dist = HERE / "dist"
    if dist.exists():
        shutil.rmtree(dist)
    dist.mkdir()
    so = strip(build_core(args.native))
    whl = build_wheel(so, ver, dist)
    built = [whl, build_extension(whl, ver, dist), build_legacy(so, ver, dist)]
    for p in built:
        if p is not None:
            print(p.relative_to(ROOT))


if __name__ == "__main__":
    main()
