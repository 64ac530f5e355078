"""The examples in clients/python/examples run as documented (short runs,
against the test server): the policy comparison prints its three rows, its
`auto` row being `marcopolo sim`'s capture rates; the env benchmark prints
a rate. Their numbers are the README's; here only that they hold together."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from conftest import Server
from test_env import FIGURE2, sim_summary

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(script: str, *args: str) -> list[dict]:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return [json.loads(line) for line in done.stdout.splitlines()]


def test_the_policy_comparison_prints_three_policies_and_autos_is_sims(server: Server) -> None:
    rows = run(
        "policies.py", "--server", server.address, "--scenario", str(FIGURE2),
        "--seeds", "3", "--interval", "20", "--json",
    )  # fmt: skip
    assert [r["policy"] for r in rows] == ["auto", "random", "greedy"]
    summaries = [sim_summary(FIGURE2, seed) for seed in (1, 2, 3)]
    rates = [s["targets_captured"] / s["targets_entered"] for s in summaries]
    auto = rows[0]
    assert abs(auto["capture_rate"] - sum(rates) / 3) < 1e-12
    assert auto["minus_auto"] == 0.0
    assert auto["ci95"][0] <= auto["capture_rate"] <= auto["ci95"][1]
    for r in rows:
        assert 0.0 <= r["capture_rate"] <= 1.0 and r["episodes"] == 3 and r["distance_m"] >= 0.0


def test_the_env_benchmark_prints_a_rate(server: Server) -> None:
    (row,) = run(
        "bench_env.py", "--server", server.address, "--scenario", str(FIGURE2),
        "--seconds", "0.5", "--window", "8",
    )  # fmt: skip
    assert row["agents"] == 10 and row["window"] == 8 and row["steps"] > 0
    assert row["steps_per_s"] > 0 and row["p50_ms"] <= row["p99_ms"]
