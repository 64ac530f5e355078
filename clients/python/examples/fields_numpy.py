"""The fields of the bundled scenario as NumPy arrays, from a server this
script starts and stops itself (`marcopolo.local_server()`: the binary the
wheel carries, or `$MARCOPOLO_BIN`, or `marcopolo` on PATH).

    python3 clients/python/examples/fields_numpy.py [--scenario FILE.toml]

It prints a few facts about the arrays: their dtypes and shapes, where
each sensor may be (the gain is NaN off its free cells), the best cell of
sensor 0, and the cell centres."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import marcopolo

FIGURE2 = Path(__file__).resolve().parents[3] / "scenarios" / "figure2.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", type=Path, default=FIGURE2, help="scenario file (default: figure2)")
    args = parser.parse_args()

    world = marcopolo.World.from_scenario(args.scenario)
    with marcopolo.local_server() as server, marcopolo.Client(server.address, timeout=120) as client:
        fields = client.compute_fields(world, gain=True, p_r=True)
    print(fields)

    gain = fields.gain  # (n_sensors, ny, nx), NaN where sensor j may not be
    print(f"gain: {gain.dtype} {gain.shape}; p_r: {fields.p_r.dtype} {fields.p_r.shape}")
    free = np.isfinite(gain).mean(axis=(1, 2))
    print("free cells per sensor: " + ", ".join(f"{share:.0%}" for share in free))
    iy, ix = np.unravel_index(np.nanargmax(gain[0]), gain[0].shape)
    print(
        f"sensor 0 gains most, {gain[0, iy, ix]:.4f}, in the cell centred at ({fields.x[ix]}, {fields.y[iy]})"
    )
    x, y = fields.x, fields.y
    print(f"cell centres: x {x[0]} .. {x[-1]}, y {y[0]} .. {y[-1]} ({fields.cell} m)")
    print(f"P_S^k = {fields.p_track_k:.4f}, area coverage = {fields.area_coverage:.4f}")


if __name__ == "__main__":
    main()
