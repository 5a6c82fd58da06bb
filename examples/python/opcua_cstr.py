"""Drive the CSTR's EPSAC controller over OPC UA from a Python client, as a PLC or SCADA
system would: the plant (the van de Vusse CSTR, simulated here) is measured, the
measurements are written to `strata serve`, `trigger` is written, and the controller's
inputs are read back and applied.

    pip install asyncua
    cargo build --release -p strata-cli
    python examples/python/opcua_cstr.py                      # starts the server itself
    python examples/python/opcua_cstr.py --url opc.tcp://127.0.0.1:4840/   # or an existing one

An existing server is one started with
`strata serve scenarios/cstr/epsac_fig2.toml --opcua 127.0.0.1:4840 --writable-references`.
The c_B reference steps from 1.09 to 0.8 mol/l at sample 20; the feed temperature steps
from 104.9 to 100 °C at sample 40, measured and written to `measured.theta0`.
"""

import argparse
import asyncio
import math
import subprocess
from pathlib import Path

from asyncua import Client, ua

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "cstr" / "epsac_fig2.toml"
SAMPLE_TIME_H = 20.0 / 3600.0        # the scenario's 20 s sample time, in the model's hours

# The study's nominal parameters (crates/strata/src/plants/cstr.rs).
K10, K20, K30 = 1.287e12, 1.287e12, 9.043e9
E1, E2, E3 = -9758.3, -9758.3, -8560.0
DH_AB, DH_BC, DH_AD = 4.2, -11.0, -41.85
RHO, CP, KW, AREA, VOLUME, M_K, CP_K, C_A0 = 0.9342, 3.01, 4032.0, 0.215, 10.0, 5.0, 2.0, 5.10


def rhs(x, u, theta0):
    """dx/dt of the CSTR, per hour: x = (c_A, c_B, theta, theta_K), u = (dilution, Q_K)."""
    ca, cb, theta, theta_k = x
    dilution, q_k = u
    inv_t = 1.0 / (theta + 273.15)
    k1, k2, k3 = K10 * math.exp(E1 * inv_t), K20 * math.exp(E2 * inv_t), K30 * math.exp(E3 * inv_t)
    r1, r2, r3 = k1 * ca, k2 * cb, k3 * ca * ca
    return (
        dilution * (C_A0 - ca) - r1 - r3,
        -dilution * cb + r1 - r2,
        dilution * (theta0 - theta) - (r1 * DH_AB + r2 * DH_BC + r3 * DH_AD) / (RHO * CP)
        + (theta_k - theta) * KW * AREA / (RHO * CP * VOLUME),
        (q_k + (theta - theta_k) * KW * AREA) / (M_K * CP_K),
    )


def plant_step(x, u, theta0, substeps=8):
    """x one sample later (RK4)."""
    h = SAMPLE_TIME_H / substeps
    for _ in range(substeps):
        k1 = rhs(x, u, theta0)
        k2 = rhs([a + 0.5 * h * b for a, b in zip(x, k1)], u, theta0)
        k3 = rhs([a + 0.5 * h * b for a, b in zip(x, k2)], u, theta0)
        k4 = rhs([a + h * b for a, b in zip(x, k3)], u, theta0)
        x = [a + h / 6.0 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
    return x


def start_server(binary: Path):
    """`strata serve` on a free loopback port; its endpoint URL and namespace."""
    process = subprocess.Popen(
        [str(binary), "serve", str(SCENARIO), "--opcua", "127.0.0.1:0", "--writable-references"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    line = process.stdout.readline()
    if not line.startswith("opcua on "):
        process.kill()
        raise SystemExit(f"strata serve did not start: {line!r}")
    url, rest = line[len("opcua on "):].split(": ", 1)
    return process, url, rest.split(", ")[0].removeprefix("namespace ")


async def drive(url: str, namespace: str, samples: int):
    async with Client(url, timeout=20) as client:
        ns = await client.get_namespace_index(namespace)
        node = lambda name: client.get_node(f"ns={ns};s={name}")  # noqa: E731
        names = ["c_A", "c_B", "theta", "theta_K"]
        measurements = [node(f"y.{n}") for n in names]
        answer = [node("u.dilution"), node("u.Q_K"), node("status"), node("sample"),
                  node("compute_us")]
        x = [2.140210530131945, 1.0903043613295518, 114.1910844205971, 112.90659291081488]
        theta0 = 104.9
        await node("measured.theta0").write_value(ua.Variant(theta0, ua.VariantType.Double))
        statuses = {}
        for k in range(samples):
            if k == 20:
                await node("reference.c_B").write_value(ua.Variant(0.8, ua.VariantType.Double))
            if k == 40:
                theta0 = 100.0
                await node("measured.theta0").write_value(
                    ua.Variant(theta0, ua.VariantType.Double))
            await client.write_values(
                measurements + [node("trigger")],
                [ua.Variant(v, ua.VariantType.Double) for v in x]
                + [ua.Variant(k + 1, ua.VariantType.UInt32)])
            dilution, q_k, status, sample, compute_us = await client.read_values(answer)
            statuses[status] = statuses.get(status, 0) + 1
            if k % 10 == 0:
                print(f"sample {sample}: c_B = {x[1]:.4f} mol/l, theta = {x[2]:.2f} °C -> "
                      f"dilution = {dilution:.3f} 1/h, Q_K = {q_k:.1f} kJ/h ({status}, "
                      f"{compute_us:.0f} µs)")
            x = plant_step(x, (dilution, q_k), theta0)
        print(f"after {samples} samples: c_B = {x[1]:.4f} mol/l (reference 0.8), "
              f"statuses {statuses}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", help="an OPC UA server already serving the CSTR scenario")
    parser.add_argument("--namespace", default="urn:strata:cstr_epsac_fig2")
    parser.add_argument("--strata", type=Path, default=ROOT / "target" / "release" / "strata",
                        help="the strata binary to start when --url is not given")
    parser.add_argument("--samples", type=int, default=80)
    args = parser.parse_args()
    if args.url:
        asyncio.run(drive(args.url, args.namespace, args.samples))
        return
    process, url, namespace = start_server(args.strata)
    try:
        asyncio.run(drive(url, namespace, args.samples))
    finally:
        process.kill()
        process.wait()


if __name__ == "__main__":
    main()
