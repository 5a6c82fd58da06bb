"""Shared fixtures: the repository's scenarios and the command-line binary to compare with."""

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="session")
def cli() -> Path:
    """The release `strata` binary of this checkout (built if it is not there yet)."""
    binary = ROOT / "target" / "release" / "strata"
    if not binary.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "strata-cli"], cwd=ROOT, check=True
        )
    return binary
