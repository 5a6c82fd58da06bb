"""`strata serve --opcua` driven by an independent OPC UA client, the PyPI `asyncua` package: a
replay of a recorded `strata run` gets the run's inputs and statuses bit for bit, across a
client that disconnects (cleanly, then abruptly) and reconnects mid-run."""

import asyncio
import csv
import math
import os
import struct
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT, SCENARIOS

asyncua = pytest.importorskip("asyncua", reason="the OPC UA tests need `pip install asyncua`")
ua = asyncua.ua

BINARY = Path(os.environ.get("STRATA_BINARY", ROOT / "target" / "release" / "strata"))
SCENARIO = SCENARIOS / "robot" / "epsac_setpoint.toml"


@pytest.fixture(scope="module")
def binary() -> Path:
    if not BINARY.exists():
        pytest.skip(f"{BINARY} is absent: build it with `cargo build --release -p strata-cli --features opcua` (or set STRATA_BINARY)")
    return BINARY


def bits(value: float) -> bytes:
    return struct.pack("<d", value)


def cell(text: str) -> float:
    return math.nan if text == "" else float(text)


def recorded_run(binary: Path, out: Path, duration: str):
    subprocess.run([str(binary), "run", str(SCENARIO), "--out", str(out), "--set",
                    f"duration={duration}"], check=True, capture_output=True)
    with open(out / "trajectory.csv", newline="") as f:
        return list(csv.DictReader(f))


class Served:
    """`strata serve SCENARIO --opcua 127.0.0.1:0 …`, stopped on exit."""

    def __init__(self, binary: Path, *args: str):
        self.process = subprocess.Popen(
            [str(binary), "serve", str(SCENARIO), "--opcua", "127.0.0.1:0", *args],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        line = self.process.stdout.readline()
        assert line.startswith("opcua on "), line
        url, rest = line[len("opcua on "):].split(": ", 1)
        self.url = url
        self.namespace = rest.split(", ")[0].removeprefix("namespace ")

    def __enter__(self):
        return self

    def __exit__(self, *_):
        self.process.kill()
        self.process.wait()


async def connected(served: Served):
    client = asyncua.Client(served.url, timeout=20)
    await client.connect()
    ns = await client.get_namespace_index(served.namespace)
    return client, ns


def test_an_asyncua_client_replays_a_run_bit_for_bit_across_reconnections(binary, tmp_path):
    rows = recorded_run(binary, tmp_path, "3.0")
    assert len(rows) >= 30
    outputs = [c[2:] for c in rows[0] if c.startswith("y.")]
    inputs = [c[2:] for c in rows[0] if c.startswith("u.")]
    references = [c[4:] for c in rows[0] if c.startswith("ref.")]

    async def drive():
        with Served(binary, "--set", "duration=3.0", "--writable-references") as served:
            client, ns = await connected(served)
            node = lambda name: client.get_node(f"ns={ns};s={name}")  # noqa: E731
            written = ([node(f"y.{n}") for n in outputs]
                       + [node(f"reference.{n}") for n in references] + [node("trigger")])
            read = [node(f"u.{n}") for n in inputs] + [node("status"), node("sample")]
            for k, row in enumerate(rows):
                if k == 10:
                    # A client that leaves cleanly and comes back.
                    await client.disconnect()
                    client, ns = await connected(served)
                elif k == 20:
                    # A client whose connection drops without a goodbye.
                    client.uaclient.protocol.transport.abort()
                    client, ns = await connected(served)
                if k in (10, 20):
                    written = [client.get_node(n.nodeid) for n in written]
                    read = [client.get_node(n.nodeid) for n in read]
                values = ([ua.DataValue(ua.Variant(cell(row[f"y.{n}"]), ua.VariantType.Double))
                           for n in outputs]
                          + [ua.DataValue(ua.Variant(cell(row[f"ref.{n}"]), ua.VariantType.Double))
                             for n in references]
                          + [ua.DataValue(ua.Variant(k + 1, ua.VariantType.UInt32))])
                await client.write_values(written, values)
                answer = await client.read_values(read)
                assert answer[-1] == k, (k, answer)
                assert answer[-2] == row["status"], (k, answer)
                for name, served_value in zip(inputs, answer):
                    assert bits(served_value) == bits(cell(row[f"u.{name}"])), (k, name)
            await client.disconnect()

    asyncio.run(drive())


def test_the_opcua_cstr_example_runs(binary, tmp_path):
    import sys

    done = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "opcua_cstr.py"),
                           "--strata", str(binary), "--samples", "50"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "after 50 samples: c_B = " in done.stdout, done.stdout
    assert list(tmp_path.iterdir()) == [], "the example writes nothing into the current folder"
