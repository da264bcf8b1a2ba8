"""Shared fixtures: every test runs from the repository root, as the documentation's examples do."""

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def at_root(monkeypatch):
    monkeypatch.chdir(ROOT)


def spinal_bin() -> str:
    """The `spinal` binary of this checkout (scripts/test.sh sets SPINAL_BIN)."""
    b = os.environ.get("SPINAL_BIN", str(ROOT / "target" / "debug" / "spinal"))
    if not Path(b).is_file():
        pytest.fail(f"the spinal binary `{b}` is missing: build it with `cargo build --bin spinal`")
    return b
