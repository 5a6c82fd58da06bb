"""Shared fixtures: the repository's scenarios and the command-line binary to compare with."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="session")
def cli() -> Path:
    """The release `strata` binary of this checkout, built from the sources as they are (cargo
    rebuilds it when a source changed and does nothing otherwise), so that the comparisons
    never run against a stale binary. `STRATA_BINARY` names a binary just built from these
    sources instead (the CI's, built once with OPC UA: a build here without the feature would
    replace it)."""
    given = os.environ.get("STRATA_BINARY")
    if given:
        binary = Path(given)
        if not binary.is_file():
            pytest.fail(f"STRATA_BINARY={given}: no such file; accepted: the path of a strata binary")
        return binary
    binary = ROOT / "target" / "release" / "strata"
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "strata-cli"], cwd=ROOT, check=True
    )
    return binary
