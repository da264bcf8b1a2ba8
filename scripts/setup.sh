#!/usr/bin/env bash
# Installs what the test suite needs beyond the Rust toolchain and Python (idempotent):
#   * Debian's aarch64 cross compiler and qemu-user, for the `spinal build --target aarch64`
#     tests (tests/export/aot.rs), and a C compiler for the x86-64 and FMU tests;
#   * Mesa's software EGL (libegl1 libegl-mesa0 libgl1-mesa-dri) and ffmpeg, for the video tests
#     (tests/sim/video.rs; `spinal sim --video` renders headless, no display or GPU);
#   * Graphviz, which lays out `spinal graph` pictures (tests/cli.rs); with `--viewer`, Xvfb and
#     the X libraries winit loads, for `spinal view`'s test (cli/tests/terminal.rs);
#   * a virtual environment, target/pyenv, with python/requirements-test.txt (pinned, PyPI):
#     fmpy, fmu-manipulation-toolbox (fmutool -check) and CMake for the FMU tests; ROBOTIS's dynamixel-sdk, the master that checks
#     `spinal fake-dynamixel` (tests/runtime/dynamixel_link.rs); eclipse-zenoh and rosbags,
#     the Zenoh robot of cli/tests/zenoh.rs and its ROS 2 message codec; maturin, pytest, NumPy,
#     Gymnasium, Ray and matplotlib for the Python package (python/).
# MuJoCo comes with the sim crate's build (docs/simulation.md).
set -euo pipefail
cd "$(dirname "$0")/.."

need=()
command -v cc >/dev/null || need+=(gcc libc6-dev)
command -v c++ >/dev/null || need+=(g++)
command -v aarch64-linux-gnu-gcc >/dev/null || need+=(gcc-aarch64-linux-gnu)
[ -f /usr/aarch64-linux-gnu/include/stdio.h ] || need+=(libc6-dev-arm64-cross)
command -v qemu-aarch64 >/dev/null || need+=(qemu-user)
python3 -m venv --help >/dev/null 2>&1 || need+=(python3-venv)
# `spinal sim --video`: headless OpenGL (Mesa's software EGL) and ffmpeg for MP4.
# `spinal graph -o x.svg` lays out with Graphviz when it is installed.
debs=(libegl1 libegl-mesa0 libgl1-mesa-dri ffmpeg graphviz)
# `scripts/setup.sh --viewer`: also Xvfb and the X libraries winit loads at run time, for the
# `viewer` feature's test (its own step in .ci/run).
if [ "${1:-}" = "--viewer" ]; then
    debs+=(xvfb xauth libxkbcommon-x11-0 libxcursor1 libxrandr2 libxi6)
fi
for p in "${debs[@]}"; do
    dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if ((${#need[@]})); then
    echo "setup: installing ${need[*]} (Debian packages)"
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

if ! target/pyenv/bin/python -c "import fmpy, fmu_manipulation_toolbox, maturin, pytest, numpy, gymnasium, ray, matplotlib, dynamixel_sdk, zenoh, rosbags, cma" 2>/dev/null || [ ! -x target/pyenv/bin/cmake ]; then
    echo "setup: installing python/requirements-test.txt into target/pyenv"
    python3 -m venv target/pyenv
    target/pyenv/bin/python -m pip install -q --disable-pip-version-check -r python/requirements-test.txt
fi
