"""Shared fixtures: the checkout's paths, and the `simple` binary that tests/python.rs built."""

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RECORDINGS = ROOT / "tests" / "data" / "simple-recordings"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def dual_npz() -> Path:
    return RECORDINGS / "dual_last.npz"


@pytest.fixture(scope="session")
def simple_bin() -> str:
    """The `simple` command line: the one cargo built for this test run, else one on PATH."""
    exe = os.environ.get("SIMPLE_BIN") or shutil.which("simple")
    if not exe:
        pytest.skip("no `simple` binary (set SIMPLE_BIN; tests/python.rs does)")
    return exe
