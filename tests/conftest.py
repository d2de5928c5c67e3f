"""Shared test fixtures. Everything runs on the CPU, no network, nothing outside the
repository: the real files tests read ship in ``tests/data`` (see its README)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parent / "data"
REALRAW = DATA / "realraw"
PASCALRAW_SAMPLE = DATA / "pascalraw-sample" / "annotations"

# Tests never touch a GPU, even on a machine that has one.
os.environ.setdefault("CUDA_VISIBLE_DEVICES", "")


@pytest.fixture(scope="session")
def realraw() -> Path:
    """The two real camera files (Canon 350D DNG, Panasonic LX3 RW2)."""
    return REALRAW


@pytest.fixture(scope="session")
def pascalraw_annotations() -> Path:
    """Ten real PASCAL RAW annotation files."""
    return PASCALRAW_SAMPLE
