"""Shared paths: the repository (configs, models) and Cargo's target folder (the Rust side of
the parity test writes there)."""

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DEFAULT = str(REPO / "configs" / "default.toml")


def target_dir() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))


@pytest.fixture
def default_config() -> str:
    return DEFAULT
