"""Shared fixtures: the repository's scenarios and the command-line binary to compare with."""

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="session")
def cli() -> Path:
    """The release `strata` binary of this checkout, built from the sources as they are (cargo
    rebuilds it when a source changed and does nothing otherwise), so that the comparisons
    never run against a stale binary."""
    binary = ROOT / "target" / "release" / "strata"
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "strata-cli"], cwd=ROOT, check=True
    )
    return binary
