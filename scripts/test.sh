#!/usr/bin/env bash
# The README's test command: installs the test tools (scripts/setup.sh), runs every Rust test,
# then builds the Python package (python/, with maturin, into target/pyenv) and runs its tests.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --workspace "$@"
cargo build -q --bin spinal
# The module is abi3 (`_spinal.abi3.so`); a version-tagged one an older build left beside it
# would be imported first.
rm -f python/pysrc/spinal/_spinal.cpython-*.so
VIRTUAL_ENV="$PWD/target/pyenv" PATH="$PWD/target/pyenv/bin:$PATH" \
    target/pyenv/bin/maturin develop -q -m python/Cargo.toml
SPINAL_BIN="$PWD/target/debug/spinal" target/pyenv/bin/python -m pytest -q python/tests
