"""The wheel as a user gets it: built by maturin (abi3, MuJoCo bundled, the robots as package
data), installed into a fresh virtual environment outside the repository, and walking the
quadruped from there — on this interpreter and, where one is installed, on a newer CPython.
"""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# What a user runs after `pip install spinal-...whl`, from an empty folder.
WALK = r"""
import os, subprocess, sys
import spinal
here = os.path.dirname(spinal.__file__)
assert not here.startswith(sys.argv[1]), f"imported from the checkout: {here}"
# MuJoCo is the wheel's own copy (spinal.libs), not the checkout's.
ext = [f for f in os.listdir(here) if f.startswith("_spinal") and f.endswith(".so")][0]
ldd = subprocess.run(["ldd", os.path.join(here, ext)], capture_output=True, text=True).stdout
mujoco = [l for l in ldd.splitlines() if "libmujoco" in l][0]
assert "spinal.libs" in mujoco and "not found" not in mujoco, mujoco
assert spinal.robots.names() == ["amos", "crab", "dacbot", "quadruped"], spinal.robots.names()
c = spinal.compile("std/neurons/matsuoka")
assert c.name == "Matsuoka" and len(c.run(100)["t"]) == 100
r = spinal.simulate("std/robots/kimura_quadruped", spinal.robots.path("quadruped"), duration=2.0)
assert r["fault"] is None and not r["fell"] and r["distance_m"] > 0.1, r
print("walked", r["distance_m"])
"""


def _built_wheel(tmp: Path) -> Path:
    """`maturin build` of python/ (the dev profile: the artefacts `maturin develop` left)."""
    bin_dir = Path(sys.executable).parent
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}
    # maturin's repair rewrites the linked library in place, and cargo's copy is the same file:
    # removing both makes cargo link afresh, before and after (else the next `maturin develop`
    # would install a module that looks for the wheel's renamed MuJoCo).
    stale = [ROOT / "target/maturin/lib_spinal.so", ROOT / "target/debug/deps/lib_spinal.so"]
    for f in stale:
        f.unlink(missing_ok=True)
    try:
        subprocess.run(
            [sys.executable, "-m", "maturin", "build", "-q", "-m", "python/Cargo.toml",
             "--profile", "dev", "-o", str(tmp)],
            cwd=ROOT, env=env, check=True, capture_output=True, text=True,
        )
    finally:
        for f in stale:
            f.unlink(missing_ok=True)
    (wheel,) = glob.glob(str(tmp / "spinal-*.whl"))
    return Path(wheel)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    return _built_wheel(tmp_path_factory.mktemp("wheel"))


def _install_and_walk(python: str, wheel: Path, tmp: Path) -> str:
    venv = tmp / "venv"
    subprocess.run([python, "-m", "venv", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    subprocess.run([py, "-m", "pip", "install", "-q", "--disable-pip-version-check", str(wheel)],
                   check=True, capture_output=True, text=True)
    out = tmp / "empty"
    out.mkdir()
    r = subprocess.run([py, "-c", WALK, str(ROOT)], cwd=out, capture_output=True, text=True,
                       env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_the_wheel_is_abi3_with_its_robots_and_metadata(wheel):
    assert wheel.name.startswith("spinal-0.1.0-cp311-abi3-manylinux"), wheel.name
    z = zipfile.ZipFile(wheel)
    names = z.namelist()
    for robot in ["quadruped", "crab", "dacbot", "amos"]:
        assert f"spinal/robots/{robot}/robot.toml" in names, robot
    assert any(n.startswith("spinal.libs/libmujoco") for n in names)
    meta = z.read(next(n for n in names if n.endswith("METADATA"))).decode()
    assert "License-Expression: MIT OR Apache-2.0" in meta, meta
    assert "Requires-Python: >=3.11" in meta and "Description-Content-Type: text/markdown" in meta


def test_a_fresh_venv_outside_the_checkout_walks_the_quadruped(wheel, tmp_path):
    assert "walked" in _install_and_walk(sys.executable, wheel, tmp_path)


def _newer_python() -> str | None:
    """A CPython 3.13 or 3.12 that runs: on PATH (Debian's, uv's) or under ~/.pyenv."""
    for v in ("3.13", "3.12"):
        candidates = sorted(glob.glob(os.path.expanduser(f"~/.pyenv/versions/{v}*/bin/python{v}")))
        if shutil.which(f"python{v}"):
            candidates.append(shutil.which(f"python{v}"))
        for c in candidates:
            if subprocess.run([c, "-c", "import venv"], capture_output=True).returncode == 0:
                return c
    return None


def test_the_same_wheel_installs_into_a_newer_cpython(wheel, tmp_path):
    python = _newer_python()
    if python is None:
        pytest.skip("no CPython 3.12 or 3.13 on this machine (PATH or ~/.pyenv): abi3 unchecked there")
    version = subprocess.run([python, "-c", "import sys; print(sys.version_info[:2])"],
                             capture_output=True, text=True, check=True).stdout
    assert "(3, 1" in version and "(3, 11)" not in version, version
    assert "walked" in _install_and_walk(python, wheel, tmp_path)
