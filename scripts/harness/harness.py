#!/usr/bin/env python3
"""The behaviour harness: what one build of marcopolo does, recorded so that
another build can be compared with it.

    harness.py record  --bin BIN --out DIR [--seeds 1-20] [--parts ...]
    harness.py compare A_DIR B_DIR
    harness.py check   --bin BIN --golden DIR

A record holds, for the build BIN:
- sim: `sim SCENARIO --seed S --json --trace FILE` for every variant of
  VARIANTS and seed: the summary (without its timing keys `wall_s`,
  `real_time_factor`) and the trace, byte for byte;
- env: the SHA-256 of 800 steps of the Python `parallel_env` (seeded random
  actions; observations, rewards, terminations and truncations);
- corpus: every bad request of CORPUS sent to `BIN serve`, with the refusal's
  code, message, field and description;
- metrics: the Prometheus text after a fixed set of calls, without the
  samples that measure time (latency buckets and sums; counts stay).

`digest.json` names every file of a record with its SHA-256, so a golden
record (committed: digests, corpus and metrics, not the traces) can be
checked against a fresh build without keeping the traces. `compare` lists
every difference and exits 1 when there is one.

The env, corpus and metrics parts need the Python package
(`pip install ./clients/python[test]`); sim needs only the binary.
"""

from __future__ import annotations

import argparse
import difflib
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIGURE2 = ROOT / "scenarios" / "figure2.toml"
OPEN_FIELD = ROOT / "scenarios" / "open_field.toml"

#: Scenario variants: (name, base file, [(table, key, TOML value), ...]).
VARIANTS = [
    ("figure2", FIGURE2, []),
    ("open_field", OPEN_FIELD, []),
    ("random_walk", FIGURE2, [("game", "strategy", '"random_walk"')]),
    ("placement", FIGURE2, [("game", "initial_placement", "true")]),
    (
        "clutter",
        FIGURE2,
        [
            ("sensing", "p_detect", "0.9"),
            ("sensing", "false_alarm_rate", "12.0"),
            ("sensing", "association", '"gated_nearest"'),
        ],
    ),
]

TIMING_KEYS = ("wall_s", "real_time_factor")
PARTS = ("sim", "env", "corpus", "metrics")
ENV_STEPS = 800


# ---- scenarios --------------------------------------------------------------


def set_key(text: str, table: str, key: str, value: str) -> str:
    """`text` with `key = value` in `[table]` (replaced, or added; the table
    is added at the end when missing). Enough TOML for the bundled files."""
    lines = text.splitlines()
    header = re.compile(r"^\s*\[([^\[\]]+)\]\s*(#.*)?$")
    start = next((i for i, line in enumerate(lines) if (m := header.match(line)) and m[1].strip() == table), None)
    if start is None:
        return text.rstrip("\n") + f"\n\n[{table}]\n{key} = {value}\n"
    end = next((i for i in range(start + 1, len(lines)) if lines[i].lstrip().startswith("[")), len(lines))
    assign = re.compile(rf"^\s*{re.escape(key)}\s*=")
    for i in range(start + 1, end):
        if assign.match(lines[i]):
            lines[i] = f"{key} = {value}"
            return "\n".join(lines) + "\n"
    lines.insert(start + 1, f"{key} = {value}")
    return "\n".join(lines) + "\n"


def write_variants(folder: Path) -> dict[str, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, base, changes in VARIANTS:
        text = base.read_text()
        for table, key, value in changes:
            text = set_key(text, table, key, value)
        path = folder / f"{name}.toml"
        path.write_text(text)
        paths[name] = path
    return paths


# ---- the record ---------------------------------------------------------------


def record_sim(binary: str, out: Path, seeds: list[int]) -> None:
    scenarios = write_variants(Path(tempfile.mkdtemp(prefix="harness-scenarios-")))
    for name, path in scenarios.items():
        folder = out / "sim" / name
        folder.mkdir(parents=True, exist_ok=True)
        for seed in seeds:
            trace = folder / f"{seed}.trace.jsonl"
            run = subprocess.run(
                [binary, "sim", str(path), "--seed", str(seed), "--json", "--trace", str(trace)],
                capture_output=True,
                text=True,
            )
            if run.returncode != 0:
                sys.exit(f"sim {name} seed {seed} failed:\n{run.stderr}")
            summary = json.loads(run.stdout)
            for key in TIMING_KEYS:
                summary.pop(key, None)
            (folder / f"{seed}.summary.json").write_text(json.dumps(summary, sort_keys=True, indent=1) + "\n")
        print(f"sim {name}: {len(seeds)} seeds", file=sys.stderr)


class Server:
    """`BIN serve` on a free loopback port (and metrics on another), stopped
    on exit."""

    def __init__(self, binary: str, metrics: bool = False) -> None:
        args = [binary, "serve", "--addr", "127.0.0.1:0"]
        if metrics:
            args += ["--metrics-addr", "127.0.0.1:0"]
        # The addresses come on stderr; a file, not a pipe, so nothing blocks.
        self.log = tempfile.TemporaryFile(mode="w+")
        self.process = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=self.log, text=True)
        self.address = self.metrics = None
        deadline = time.monotonic() + 60
        while self.address is None or (metrics and self.metrics is None):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.log.seek(0)
                sys.exit(f"marcopolo serve did not start:\n{self.log.read()}")
            time.sleep(0.05)
            self.log.seek(0)
            text = self.log.read()
            listening = re.search(r"listening on (\S+)", text)
            on = re.search(r"metrics on (\S+)", text)
            self.address = listening and listening[1]
            self.metrics = on and on[1]

    def __enter__(self) -> Server:
        return self

    def __exit__(self, *exc: object) -> None:
        self.process.terminate()
        self.process.wait(timeout=30)


def record_env(binary: str, out: Path) -> None:
    import numpy as np

    import marcopolo.env

    digest = hashlib.sha256()
    with Server(binary) as server:
        env = marcopolo.env.parallel_env(server.address, str(FIGURE2), window=11, decision_interval=1.0)
        try:
            for i, agent in enumerate(env.possible_agents):
                env.action_space(agent).seed(7 + i)
            observations, _ = env.reset(seed=3)
            steps = 0
            while steps < ENV_STEPS:
                for agent in sorted(observations):
                    for key in sorted(observations[agent]):
                        digest.update(np.ascontiguousarray(observations[agent][key]).tobytes())
                if not env.agents:
                    observations, _ = env.reset(seed=4 + steps)
                    continue
                actions = {a: env.action_space(a).sample() for a in env.agents}
                observations, rewards, terminations, truncations, _ = env.step(actions)
                for agent in sorted(rewards):
                    digest.update(np.float64(rewards[agent]).tobytes())
                    digest.update(bytes([terminations[agent], truncations[agent]]))
                steps += 1
        finally:
            env.close()
    (out / "env.json").write_text(json.dumps({"steps": ENV_STEPS, "sha256": digest.hexdigest()}, indent=1) + "\n")
    print(f"env: {ENV_STEPS} steps", file=sys.stderr)


def snapshot_of(binary: str, scenario: Path):
    from marcopolo._proto import pb

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "world.binpb"
        subprocess.run([binary, "snapshot", str(scenario), "--out", str(path)], check=True, capture_output=True)
        return pb.WorldSnapshot.FromString(path.read_bytes())


def corpus(binary: str):
    """The bad requests: (name, service, method, request)."""
    from marcopolo._proto import pb

    world = snapshot_of(binary, FIGURE2)
    figure2 = FIGURE2.read_text()

    def snap(edit):
        s = pb.WorldSnapshot()
        s.CopyFrom(world)
        edit(s)
        return s

    def fields(edit, **flags):
        return pb.ComputeFieldsRequest(snapshot=snap(edit), gain=True, **flags)

    def game(**kw):
        kw.setdefault("scenario", pb.GameScenario(scenario_toml=figure2))
        return pb.CreateGameRequest(**kw)

    def settings(text):
        return pb.CreateGameRequest(scenario=pb.GameScenario(snapshot=pb.SnapshotGame(world=world, settings_toml=text)))

    track = pb.Track(
        target=0,
        detections=[
            pb.Detection(t=1.0, position=pb.Point(x=40, y=10), sensor=0),
            pb.Detection(t=9.0, position=pb.Point(x=42, y=30), sensor=1),
        ],
    )
    good = lambda s: None  # noqa: E731
    f, g = "FieldService", "GameService"
    return [
        ("fields_no_snapshot", f, "ComputeFields", pb.ComputeFieldsRequest(gain=True)),
        ("fields_radius_negative", f, "ComputeFields", fields(lambda s: setattr(s.sensors[2], "radius", -1.0))),
        ("fields_speed_nan", f, "ComputeFields", fields(lambda s: setattr(s.sensors[0], "speed", float("nan")))),
        ("fields_kind_unspecified", f, "ComputeFields", fields(lambda s: setattr(s.sensors[1], "kind", 0))),
        ("fields_kind_unknown", f, "ComputeFields", fields(lambda s: setattr(s.sensors[1], "kind", 9))),
        ("fields_area_two_vertices", f, "ComputeFields", fields(lambda s: s.area.vertices.__delitem__(slice(2, None)))),
        ("fields_cell_zero", f, "ComputeFields", fields(lambda s: setattr(s.grid, "cell", 0.0))),
        ("fields_k_zero", f, "ComputeFields", fields(lambda s: setattr(s.coverage, "k", 0))),
        ("fields_epsilon_high", f, "ComputeFields", fields(lambda s: setattr(s.coverage, "epsilon", 1.5))),
        ("fields_lines_over_cap", f, "ComputeFields", fields(lambda s: (setattr(s.coverage, "n_theta", 100000), setattr(s.coverage, "n_rho", 100000)))),
        ("fields_cells_over_cap", f, "ComputeFields", fields(lambda s: setattr(s.grid, "cell", 0.01))),
        ("fields_track_nan", f, "ComputeFields", fields(lambda s: s.tracks.append(pb.Track(target=1, detections=[pb.Detection(t=float("nan"), position=pb.Point(x=1, y=1), sensor=0), pb.Detection(t=5.0, position=pb.Point(x=9, y=9), sensor=1)])))),
        ("fields_track_sensor_unknown", f, "ComputeFields", fields(lambda s: s.tracks.append(pb.Track(target=1, detections=[pb.Detection(t=1.0, position=pb.Point(x=1, y=1), sensor=0), pb.Detection(t=5.0, position=pb.Point(x=9, y=9), sensor=99)])))),
        ("fields_encoding_unknown", f, "ComputeFields", fields(good, encoding=7)),
        ("fields_reward_negative", f, "ComputeFields", fields(lambda s: setattr(s.reward, "w_d", -1.0))),
        ("fields_pursuit_unknown", f, "ComputeFields", fields(lambda s: setattr(s.pursuit, "strategy", 9))),
        ("path_sensor_unknown", f, "PlanPath", pb.PlanPathRequest(snapshot=world, sensor=40, goal=pb.Point(x=50, y=50))),
        ("path_goal_outside", f, "PlanPath", pb.PlanPathRequest(snapshot=world, sensor=0, goal=pb.Point(x=-500, y=50))),
        ("path_goal_nan", f, "PlanPath", pb.PlanPathRequest(snapshot=world, sensor=0, goal=pb.Point(x=float("nan"), y=50))),
        ("path_cost_unknown", f, "PlanPath", pb.PlanPathRequest(snapshot=world, sensor=0, goal=pb.Point(x=50, y=50), cost=9)),
        ("deploy_no_track", f, "Deploy", pb.DeployRequest(snapshot=world, target=77)),
        ("deploy_busy_unknown", f, "Deploy", pb.DeployRequest(snapshot=snap(lambda s: s.tracks.append(track)), target=0, busy=[99])),
        ("associate_time_order", f, "Associate", pb.AssociateRequest(detections=[pb.Detection(t=5.0, position=pb.Point(x=1, y=1)), pb.Detection(t=2.0, position=pb.Point(x=2, y=2))])),
        ("associate_position_nan", f, "Associate", pb.AssociateRequest(detections=[pb.Detection(t=5.0, position=pb.Point(x=float("nan"), y=1))])),
        ("associate_speed_negative", f, "Associate", pb.AssociateRequest(gate=pb.AssociationGate(target_speed_min=-1.0))),
        ("associate_speeds_swapped", f, "Associate", pb.AssociateRequest(gate=pb.AssociationGate(target_speed_min=3.0, target_speed_max=1.0))),
        ("associate_sigma_negative", f, "Associate", pb.AssociateRequest(gate=pb.AssociationGate(detection_sigma=-0.5))),
        ("associate_gate_probability", f, "Associate", pb.AssociateRequest(gate=pb.AssociationGate(gate_probability=1.5))),
        ("associate_coast_negative", f, "Associate", pb.AssociateRequest(gate=pb.AssociationGate(max_coast=-1.0))),
        ("associate_track_unordered", f, "Associate", pb.AssociateRequest(tracks=[pb.Track(target=0, detections=[pb.Detection(t=9.0, position=pb.Point(x=1, y=1)), pb.Detection(t=1.0, position=pb.Point(x=1, y=2))])])),
        ("game_no_scenario", g, "CreateGame", pb.CreateGameRequest()),
        ("game_toml_syntax", g, "CreateGame", game(scenario=pb.GameScenario(scenario_toml="[area\n"))),
        ("game_toml_unknown_key", g, "CreateGame", game(scenario=pb.GameScenario(scenario_toml=figure2.replace("[game]", "[game]\nspeeed = 3")))),
        ("game_toml_dt_negative", g, "CreateGame", game(scenario=pb.GameScenario(scenario_toml=set_key(figure2, "game", "dt", "-1.0")))),
        ("game_snapshot_no_world", g, "CreateGame", pb.CreateGameRequest(scenario=pb.GameScenario(snapshot=pb.SnapshotGame()))),
        ("game_settings_unknown_table", g, "CreateGame", settings("[reward]\nw_d = 1.0\n")),
        ("game_settings_dt_zero", g, "CreateGame", settings("[game]\ndt = 0.0\n")),
        ("game_settings_speed_order", g, "CreateGame", settings("[targets]\nspeed = [2.0, 1.0]\n")),
        ("game_settings_p_detect", g, "CreateGame", settings("[sensing]\np_detect = 1.5\n")),
        ("game_settings_type", g, "CreateGame", settings('[targets]\ncount = "3"\n')),
        ("game_controlled_unknown", g, "CreateGame", game(controlled=[0, 30])),
        ("game_controlled_twice", g, "CreateGame", game(controlled=[1, 1])),
        ("game_interval", g, "CreateGame", game(decision_interval=0.7)),
        ("game_window_zero", g, "CreateGame", game(observation=pb.ObservationOptions(window=0))),
        ("game_window_big", g, "CreateGame", game(observation=pb.ObservationOptions(window=300))),
        ("game_encoding_unknown", g, "CreateGame", game(observation=pb.ObservationOptions(encoding=5))),
        ("game_reward_nan", g, "CreateGame", game(reward=pb.RewardOptions(kth=float("nan")))),
        ("step_unknown_game", g, "Step", pb.StepRequest(game_id="nope")),
        ("close_unknown_game", g, "CloseGame", pb.CloseGameRequest(game_id="nope")),
        ("render_unknown_game", g, "RenderGame", pb.RenderGameRequest(game_id="nope")),
    ]


def game_corpus():
    """Bad Steps and RenderGames of a live game: (name, method, request
    built from the game id)."""
    from marcopolo._proto import pb

    return [
        ("step_missing_action", "Step", lambda gid: pb.StepRequest(game_id=gid, actions=[pb.Action(sensor=0, auto=pb.Auto())])),
        ("step_not_controlled", "Step", lambda gid: pb.StepRequest(game_id=gid, actions=[pb.Action(sensor=0, auto=pb.Auto()), pb.Action(sensor=1, auto=pb.Auto()), pb.Action(sensor=5, auto=pb.Auto())])),
        ("step_duplicate", "Step", lambda gid: pb.StepRequest(game_id=gid, actions=[pb.Action(sensor=0, auto=pb.Auto()), pb.Action(sensor=0, stay=pb.Stay())])),
        ("step_no_action", "Step", lambda gid: pb.StepRequest(game_id=gid, actions=[pb.Action(sensor=0), pb.Action(sensor=1, auto=pb.Auto())])),
        ("step_goto_nan", "Step", lambda gid: pb.StepRequest(game_id=gid, actions=[pb.Action(sensor=0, goto=pb.Point(x=float("nan"), y=1)), pb.Action(sensor=1, auto=pb.Auto())])),
        ("step_goto_not_free", "Step", lambda gid: pb.StepRequest(game_id=gid, actions=[pb.Action(sensor=0, goto=pb.Point(x=-50, y=1)), pb.Action(sensor=1, auto=pb.Auto())])),
        ("step_move_unspecified", "Step", lambda gid: pb.StepRequest(game_id=gid, actions=[pb.Action(sensor=0, move=0), pb.Action(sensor=1, auto=pb.Auto())])),
        ("step_move_unknown", "Step", lambda gid: pb.StepRequest(game_id=gid, actions=[pb.Action(sensor=0, move=12), pb.Action(sensor=1, auto=pb.Auto())])),
        ("render_width_small", "RenderGame", lambda gid: pb.RenderGameRequest(game_id=gid, width=5)),
        ("render_width_big", "RenderGame", lambda gid: pb.RenderGameRequest(game_id=gid, width=5000)),
    ]


def refusal(error) -> dict:
    from marcopolo.errors import ServiceError

    e = ServiceError.from_rpc_error(error)
    return {"code": e.code.name, "message": e.message, "field": e.field, "description": e.description}


def record_corpus(binary: str, out: Path) -> None:
    import grpc

    from marcopolo._proto import pb, rpc

    answers = {}
    with Server(binary) as server, grpc.insecure_channel(server.address) as channel:
        stubs = {"FieldService": rpc.FieldServiceStub(channel), "GameService": rpc.GameServiceStub(channel)}
        for name, service, method, request in corpus(binary):
            try:
                getattr(stubs[service], method)(request, timeout=60)
                answers[name] = {"code": "OK"}
            except grpc.RpcError as error:
                answers[name] = refusal(error)
        games = stubs["GameService"]
        created = games.CreateGame(
            pb.CreateGameRequest(scenario=pb.GameScenario(scenario_toml=FIGURE2.read_text()), controlled=[0, 1]),
            timeout=60,
        )
        for name, method, build in game_corpus():
            try:
                getattr(games, method)(build(created.game_id), timeout=60)
                answers[name] = {"code": "OK"}
            except grpc.RpcError as error:
                answers[name] = refusal(error)
        # A refused Step leaves the game as it was: the next good Step plays.
        step = games.Step(
            pb.StepRequest(
                game_id=created.game_id,
                actions=[pb.Action(sensor=0, auto=pb.Auto()), pb.Action(sensor=1, auto=pb.Auto())],
            ),
            timeout=60,
        )
        answers["step_after_refusals"] = {"code": "OK", "time": step.observation.time}
        games.CloseGame(pb.CloseGameRequest(game_id=created.game_id), timeout=60)
    (out / "corpus.json").write_text(json.dumps(answers, indent=1, sort_keys=True) + "\n")
    print(f"corpus: {len(answers)} requests", file=sys.stderr)


#: Samples that measure time, not what was asked.
TIMED = re.compile(r"^marcopolo_request_seconds_(bucket|sum)\b")


def record_metrics(binary: str, out: Path) -> None:
    import grpc

    from marcopolo._proto import pb, rpc

    world = snapshot_of(binary, FIGURE2)
    with Server(binary, metrics=True) as server, grpc.insecure_channel(server.address) as channel:
        fields, games = rpc.FieldServiceStub(channel), rpc.GameServiceStub(channel)
        calls = [
            lambda: fields.ComputeFields(pb.ComputeFieldsRequest(snapshot=world, gain=True, p_r=True)),
            lambda: fields.ComputeFields(pb.ComputeFieldsRequest()),
            lambda: fields.PlanPath(pb.PlanPathRequest(snapshot=world, sensor=0, goal=pb.Point(x=50, y=50))),
            lambda: fields.Deploy(pb.DeployRequest(snapshot=world, target=0)),
            lambda: fields.Associate(pb.AssociateRequest(detections=[pb.Detection(t=1.0, position=pb.Point(x=3, y=4))])),
        ]
        for call in calls:
            try:
                call()
            except grpc.RpcError:
                pass
        created = games.CreateGame(
            pb.CreateGameRequest(scenario=pb.GameScenario(scenario_toml=FIGURE2.read_text()), controlled=[0]),
            timeout=60,
        )
        for _ in range(3):
            games.Step(pb.StepRequest(game_id=created.game_id, actions=[pb.Action(sensor=0, auto=pb.Auto())]))
        games.RenderGame(pb.RenderGameRequest(game_id=created.game_id, width=64))
        games.CloseGame(pb.CloseGameRequest(game_id=created.game_id))
        try:
            games.CloseGame(pb.CloseGameRequest(game_id=created.game_id))
        except grpc.RpcError:
            pass
        with urllib.request.urlopen(f"http://{server.metrics}/metrics", timeout=30) as reply:
            text = reply.read().decode()
    kept = [line for line in text.splitlines() if not TIMED.match(line)]
    (out / "metrics.txt").write_text("\n".join(kept) + "\n")
    print(f"metrics: {len(kept)} lines", file=sys.stderr)


def write_digest(out: Path) -> None:
    digest = {}
    for path in sorted(out.rglob("*")):
        if path.is_file() and path.name != "digest.json":
            digest[str(path.relative_to(out))] = hashlib.sha256(path.read_bytes()).hexdigest()
    (out / "digest.json").write_text(json.dumps(digest, indent=1, sort_keys=True) + "\n")


def record(binary: str, out: Path, seeds: list[int], parts: list[str], golden: str | None = None) -> None:
    """Records `binary` into `out`; with `golden` (a name for the build) as a
    golden record: traces kept only as digests, no machine paths."""
    out.mkdir(parents=True, exist_ok=True)
    binary = str(Path(binary).resolve())
    if "sim" in parts:
        record_sim(binary, out, seeds)
    if "env" in parts:
        record_env(binary, out)
    if "corpus" in parts:
        record_corpus(binary, out)
    if "metrics" in parts:
        record_metrics(binary, out)
    build = {"bin": binary} if golden is None else {"recorded_from": golden}
    build.update(seeds=seeds, parts=parts)
    (out / "build.json").write_text(json.dumps(build, indent=1) + "\n")
    write_digest(out)
    if golden is not None:
        for trace in out.rglob("*.trace.jsonl"):
            trace.unlink()


# ---- comparing ------------------------------------------------------------------


def differences(a: Path, b: Path) -> list[str]:
    """What differs between two records, file by file (by digest where a
    side holds only the digest, as a golden record does)."""
    da = json.loads((a / "digest.json").read_text())
    db = json.loads((b / "digest.json").read_text())
    da.pop("build.json", None)
    db.pop("build.json", None)
    found = []
    for name in sorted(set(da) | set(db)):
        if name not in db:
            found.append(f"{name}: only in {a}")
        elif name not in da:
            found.append(f"{name}: only in {b}")
        elif da[name] != db[name]:
            found.append(f"{name}: differs" + detail(a / name, b / name))
    return found


def detail(a: Path, b: Path) -> str:
    if not (a.exists() and b.exists()):
        return " (digest)"
    if a.suffix == ".json" and a.name in ("corpus.json",):
        ja, jb = json.loads(a.read_text()), json.loads(b.read_text())
        lines = [f"\n    {k}: {ja.get(k)} -> {jb.get(k)}" for k in sorted(set(ja) | set(jb)) if ja.get(k) != jb.get(k)]
        return "".join(lines)
    la, lb = a.read_text().splitlines(), b.read_text().splitlines()
    first = next((i for i, (x, y) in enumerate(zip(la, lb)) if x != y), min(len(la), len(lb)))
    changed = [
        line[:300]
        for line in difflib.unified_diff(la, lb, lineterm="", n=0)
        if line[:1] in "+-" and not line.startswith(("+++", "---"))
    ]
    shown = "".join(f"\n    {line}" for line in changed[:20])
    more = f"\n    ... {len(changed) - 20} more changed lines" if len(changed) > 20 else ""
    return f" from line {first + 1}:{shown}{more}"


def seeds_of(text: str) -> list[int]:
    seeds = []
    for part in text.split(","):
        if "-" in part:
            lo, hi = part.split("-")
            seeds += range(int(lo), int(hi) + 1)
        else:
            seeds.append(int(part))
    return seeds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="record what BIN does")
    rec.add_argument("--bin", required=True)
    rec.add_argument("--out", required=True, type=Path)
    rec.add_argument("--seeds", default="1-20")
    rec.add_argument("--parts", default=",".join(PARTS))
    rec.add_argument("--golden", metavar="BUILD", help="write a golden record (traces as digests only), naming the build")
    cmp_ = sub.add_parser("compare", help="list what differs between two records")
    cmp_.add_argument("a", type=Path)
    cmp_.add_argument("b", type=Path)
    chk = sub.add_parser("check", help="record BIN as the golden record was made and compare")
    chk.add_argument("--bin", required=True)
    chk.add_argument("--golden", required=True, type=Path)
    args = parser.parse_args()

    if args.command == "record":
        parts = args.parts.split(",")
        unknown = [p for p in parts if p not in PARTS]
        if unknown:
            parser.error(f"--parts: unknown {unknown} (known: {', '.join(PARTS)})")
        record(args.bin, args.out, seeds_of(args.seeds), parts, args.golden)
        return 0
    if args.command == "compare":
        found = differences(args.a, args.b)
    else:
        build = json.loads((args.golden / "build.json").read_text())
        with tempfile.TemporaryDirectory() as fresh:
            record(args.bin, Path(fresh), build["seeds"], build["parts"])
            found = differences(args.golden, Path(fresh))
    for line in found:
        print(line)
    print(f"{len(found)} difference(s)", file=sys.stderr)
    return 1 if found else 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
