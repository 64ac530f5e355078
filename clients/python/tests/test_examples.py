"""The examples in clients/python/examples run as documented (short runs,
against the test server): the policy comparison prints its three rows, its
`auto` row being `marcopolo sim`'s capture rates; the env benchmark prints
a rate; the NumPy example starts its own server and prints the arrays'
facts, which must be the test server's fields; the vector benchmark prints
its three setups; the PPO example trains one rollout where
Stable-Baselines3 is installed. Their numbers are the guide's (docs/results/policies.md,
docs/benchmarks); here only that they hold together."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import Server
from test_env import FIGURE2, sim_summary

import marcopolo

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_text(script: str, *args: str) -> str:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def run(script: str, *args: str) -> list[dict]:
    return [json.loads(line) for line in run_text(script, *args).splitlines()]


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


def test_the_numpy_example_starts_its_own_server_and_prints_the_fields(client: marcopolo.Client) -> None:
    out = run_text("fields_numpy.py")
    fields = client.compute_fields(marcopolo.World.from_scenario(FIGURE2), gain=True, p_r=True)
    lines = out.splitlines()
    assert lines[0] == repr(fields), out
    assert "array(" not in out and "nan," not in out, out
    assert f"gain: float32 {fields.gain.shape}; p_r: float32 {fields.p_r.shape}" in lines, out
    free = np.isfinite(fields.gain).mean(axis=(1, 2))
    assert "free cells per sensor: " + ", ".join(f"{share:.0%}" for share in free) in lines, out
    best = re.search(r"sensor 0 gains most, ([0-9.]+), in the cell centred at \(([0-9.]+), ([0-9.]+)\)", out)
    assert best, out
    assert float(best.group(1)) == round(float(np.nanmax(fields.gain[0])), 4)
    ix = int(np.searchsorted(fields.x, np.float32(best.group(2))))
    iy = int(np.searchsorted(fields.y, np.float32(best.group(3))))
    assert fields.gain[0, iy, ix] == np.nanmax(fields.gain[0])
    assert f"P_S^k = {fields.p_track_k:.4f}, area coverage = {fields.area_coverage:.4f}" in lines, out


def test_the_vector_benchmark_prints_one_env_and_both_vector_envs(server: Server) -> None:
    rows = run(
        "bench_vector.py", "--server", server.address, "--scenario", str(FIGURE2),
        "--seconds", "0.5", "--window", "8",
    )  # fmt: skip
    setups = [(r["setup"], r["workers"]) for r in rows]
    assert setups == [("one env", 0), ("vector env", 0), ("vector env", 2)]
    assert all(r["steps_per_s"] > 0 for r in rows)
    assert rows[1]["games"] == rows[2]["games"] == 2


def test_the_ppo_example_trains_one_rollout_where_stable_baselines3_is_installed(server: Server) -> None:
    # PyPI's torch (which Stable-Baselines3 needs) is a CUDA build of several
    # gigabytes, so CI does not install it; the guide's numbers come from a
    # run by hand. Where it is installed, one short rollout must run.
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 (and torch) not installed")
    (row,) = run(
        "train_ppo.py", "--server", server.address, "--scenario", str(FIGURE2),
        "--steps", "64", "--workers", "0",
    )  # fmt: skip
    assert row["timesteps"] >= 64
    assert np.isfinite(row["mean_reward_trained"]) and np.isfinite(row["mean_reward_random"])
