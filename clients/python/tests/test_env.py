"""marcopolo.env against a real server: PettingZoo's and Gymnasium's own
checks, the same game as `marcopolo sim` with every sensor on AUTO,
reproducible resets, the picture, and bad input named without losing the
game or the server."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from conftest import Server, binary
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test

import marcopolo
import marcopolo.env

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"
FIGURE2 = SCENARIOS / "figure2.toml"
OPEN_FIELD = SCENARIOS / "open_field.toml"


def sim_summary(scenario: Path, seed: int) -> dict:
    """`marcopolo sim --json`'s summary, timing keys aside."""
    import subprocess

    done = subprocess.run(
        [str(binary()), "sim", str(scenario), "--seed", str(seed), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    summary = json.loads(done.stdout)
    del summary["wall_s"], summary["real_time_factor"]
    return summary


def test_the_parallel_env_passes_pettingzoos_api_test(server: Server) -> None:
    env = marcopolo.env.parallel_env(server.address, FIGURE2, decision_interval=10.0)
    try:
        # 1200 s at 10 s a step: episodes end by truncation within the cycles.
        parallel_api_test(env, num_cycles=200)
    finally:
        env.close()


def test_the_parallel_env_passes_pettingzoos_seed_test(server: Server) -> None:
    parallel_seed_test(lambda: marcopolo.env.parallel_env(server.address, FIGURE2, decision_interval=10.0))


def test_the_single_agent_env_passes_gymnasiums_env_checker(server: Server) -> None:
    # Through gymnasium.make, so the checker also makes it anew for each
    # render mode and closes one twice.
    made = gymnasium.make(
        "marcopolo/Sensor-v0",
        server=server.address,
        scenario=FIGURE2,
        sensor=1,
        decision_interval=10.0,
        render_mode="rgb_array",
    )
    env = made.unwrapped
    assert isinstance(env, marcopolo.env.MarcopoloEnv) and env.spec is not None
    try:
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            check_env(env)
        # What it may still say: the detections channel has no upper bound.
        allowed = ("maximum value is infinity",)
        unexpected = [str(w.message) for w in seen if not any(a in str(w.message) for a in allowed)]
        assert not unexpected, unexpected
    finally:
        env.close()


@pytest.mark.parametrize("seed", [2, 5])
def test_every_agent_on_auto_plays_sims_game(server: Server, seed: int) -> None:
    env = marcopolo.env.parallel_env(server.address, FIGURE2, decision_interval=10.0)
    try:
        env.reset(seed=seed)
        rewards = 0.0
        while env.agents:
            _, reward, _, truncations, infos = env.step({a: 0 for a in env.agents})
            rewards += sum(reward.values())
        assert all(truncations.values())
        summaries = [info["summary"] for info in infos.values()]
        assert all(s == summaries[0] for s in summaries)
        assert summaries[0] == sim_summary(FIGURE2, seed)
        # Detections earn reward; the team made some.
        assert summaries[0]["detections"] > 0 and rewards != 0.0
    finally:
        env.close()


def test_the_single_agent_env_on_auto_plays_sims_game(server: Server) -> None:
    env = marcopolo.env.single_agent_env(server.address, FIGURE2, sensor=4, decision_interval=20.0)
    try:
        env.reset(seed=3)
        truncated, info = False, {}
        while not truncated:
            _, _, terminated, truncated, info = env.step(0)
            assert terminated is False
        assert info["summary"] == sim_summary(FIGURE2, 3)
    finally:
        env.close()


def _episode(env: marcopolo.env.MarcopoloParallelEnv, seed: int | None, steps: int) -> list:
    """Observations and rewards of `steps` seeded random steps after reset."""
    observations, _ = env.reset(seed=seed)
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(100 + i)
    seen = [observations]
    for _ in range(steps):
        observations, rewards, _, _, _ = env.step({a: env.action_space(a).sample() for a in env.agents})
        seen.append((observations, rewards))
    return seen


def _same(a: object, b: object) -> bool:
    return gymnasium.utils.env_checker.data_equivalence(a, b, exact=True)


def test_reset_with_a_seed_replays_the_episode_and_without_one_draws_the_next(server: Server) -> None:
    env = marcopolo.env.parallel_env(server.address, OPEN_FIELD, window=7, decision_interval=2.0)
    try:
        # 300 s of the game: targets enter, and seeds differ by them.
        first = _episode(env, 11, 150)
        assert _same(first, _episode(env, 11, 150))
        assert not _same(first, _episode(env, 12, 150))
        # Without a seed: the next one drawn from the generator the last
        # seed set, so the sequence replays too.
        _episode(env, 11, 0)
        after_11 = _episode(env, None, 150)
        _episode(env, 11, 0)
        assert _same(after_11, _episode(env, None, 150))
        assert not _same(after_11, first)
    finally:
        env.close()


def test_observations_lie_in_the_spaces_and_move_actions_move(server: Server) -> None:
    env = marcopolo.env.parallel_env(server.address, OPEN_FIELD, controlled=[0, 3], window=9)
    try:
        observations, infos = env.reset(seed=4)
        assert env.possible_agents == ["sensor_0", "sensor_3"]
        assert infos["sensor_3"]["kind"] in ("ugv", "uav")
        for agent, o in observations.items():
            assert o in env.observation_space(agent)
            assert o["window"].shape == (5, 9, 9) and o["window"].dtype == np.float32
            # The sensor's own cell is free for its kind.
            assert o["window"][0, 4, 4] == 1.0
        start = observations["sensor_0"]["position"].copy()
        # MOVE north (action 2 + Direction.NORTH) for ten steps of dt.
        north = 2 + int(marcopolo.Direction.NORTH)
        for _ in range(10):
            observations, *_ = env.step({"sensor_0": north, "sensor_3": 1})
        moved = observations["sensor_0"]["position"] - start
        assert moved[1] > 0 and abs(moved[0]) < 1e-3, moved
        assert all(observations[a] in env.observation_space(a) for a in observations)
    finally:
        env.close()


def test_render_returns_the_figure_2_picture(server: Server) -> None:
    env = marcopolo.env.parallel_env(
        server.address, FIGURE2, controlled=[0], decision_interval=10.0, render_mode="rgb_array"
    )
    try:
        env.reset(seed=1)
        start = env.render()
        assert start.dtype == np.uint8 and start.ndim == 3 and start.shape[2] == 3
        assert start.shape[1] > 400 and start.shape[0] > 300
        # Drawn on, but mostly the white page.
        white = np.all(start == 255, axis=2).mean()
        assert 0.2 < white < 0.99, white
        while env.agents:
            env.step({"sensor_0": 0})
        end = env.render()
        assert end.shape == start.shape and not np.array_equal(end, start)
    finally:
        env.close()
    quiet = marcopolo.env.parallel_env(server.address, FIGURE2, controlled=[0])
    try:
        quiet.reset(seed=1)
        with pytest.warns(UserWarning, match="render_mode"):
            assert quiet.render() is None
    finally:
        quiet.close()


def test_human_mode_shows_each_frame_in_a_matplotlib_figure_headless(server: Server) -> None:
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")  # headless: the figure is drawn, not shown
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    env = marcopolo.env.parallel_env(
        server.address, FIGURE2, controlled=[0], decision_interval=300.0, render_mode="human"
    )
    assert env.metadata["render_modes"] == ["human", "rgb_array"]
    window = env._session.window
    try:
        assert window is not None and window.frame is None
        env.reset(seed=1)
        # reset shows the first frame, in a figure of its own.
        first = window.frame
        assert first is not None and first.dtype == np.uint8 and first.ndim == 3
        (number,) = set(plt.get_fignums()) - before
        shown = plt.figure(number).axes[0].images[0].get_array()
        assert np.array_equal(np.asarray(shown), first)
        env.step({"sensor_0": 0})
        # step shows the next, in the same figure; render() shows it and returns None.
        assert set(plt.get_fignums()) - before == {number}
        assert not np.array_equal(window.frame, first)
        assert np.array_equal(np.asarray(plt.figure(number).axes[0].images[0].get_array()), window.frame)
        assert env.render() is None
        # The canvas holds the drawn frame: its pixels are the picture's.
        canvas = np.asarray(plt.figure(number).canvas.buffer_rgba())[..., :3]
        assert canvas.shape == window.frame.shape
        assert (canvas == window.frame).mean() > 0.99
    finally:
        env.close()
    # close() closes the figure; again is a no-op.
    assert number not in plt.get_fignums()
    env.close()
    single = marcopolo.env.single_agent_env(server.address, FIGURE2, sensor=0, render_mode="human")
    try:
        single.reset(seed=2)
        assert single._session.window.frame is not None
        assert single.render() is None
    finally:
        single.close()


def test_an_env_without_a_server_uses_the_local_one() -> None:
    # No address: the process's shared local server, started on first use.
    env = marcopolo.env.single_agent_env(scenario=FIGURE2, sensor=3, decision_interval=300.0)
    try:
        env.reset(seed=1)
        _, reward, _, _, info = env.step(0)
        assert info["sensor"] == 3 and isinstance(reward, float)
    finally:
        env.close()
    with marcopolo.Client() as client:
        assert client.local is not None and client.local.running
        assert client.health() == "SERVING"


def test_dict_actions_goto_and_a_goto_off_the_free_cells_is_refused_by_name(server: Server) -> None:
    env = marcopolo.env.parallel_env(
        server.address, OPEN_FIELD, controlled=[1], action_type="dict", decision_interval=5.0
    )
    try:
        env.reset(seed=2)
        space = env.action_space("sensor_1")
        assert isinstance(space, gymnasium.spaces.Dict)
        goal = np.array([20.0, 20.0], np.float32)
        for _ in range(20):
            observations, *_ = env.step({"sensor_1": {"action": 3, "direction": 0, "goal": goal}})
        assert np.linalg.norm(observations["sensor_1"]["position"] - goal) < 1.5
        before = observations["sensor_1"]["scalars"][0]
        with pytest.raises(marcopolo.ServiceError) as refused:
            env.step({"sensor_1": {"action": 3, "direction": 0, "goal": np.array([-50.0, 20.0])}})
        assert refused.value.field == "actions[0].goto"
        # The game is as it was: the next step plays one interval from there.
        observations, *_ = env.step({"sensor_1": {"action": 1, "direction": 0, "goal": goal}})
        assert observations["sensor_1"]["scalars"][0] == pytest.approx(before + 5.0)
        assert np.linalg.norm(observations["sensor_1"]["position"] - goal) < 1.5
    finally:
        env.close()


def test_bad_actions_are_named_and_change_nothing(server: Server) -> None:
    env = marcopolo.env.parallel_env(server.address, OPEN_FIELD, controlled=[0, 1], window=5)
    try:
        before, _ = env.reset(seed=6)
        bad = [
            ({"sensor_0": 10, "sensor_1": 0}, "actions['sensor_0']: 10 is not in 0 to 9"),
            ({"sensor_0": 1.5, "sensor_1": 0}, "actions['sensor_0']: expected an integer"),
            ({"sensor_0": 0}, "no action for 'sensor_1'"),
            ({"sensor_0": 0, "sensor_1": 0, "sensor_7": 0}, "'sensor_7' is not an agent"),
        ]
        for actions, message in bad:
            with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
                env.step(actions)
        after, *_ = env.step({"sensor_0": 0, "sensor_1": 0})
        # The first step played from time 0: the refusals played nothing.
        assert after["sensor_0"]["scalars"][0] == pytest.approx(0.5)
        assert before["sensor_0"]["scalars"][0] == 0.0
    finally:
        env.close()


def test_bad_arguments_are_named_and_the_server_keeps_serving(server: Server) -> None:
    cases = [
        (dict(controlled=[99]), "controlled[0]"),
        (dict(window=0), "observation.window"),
        (dict(decision_interval=0.3), "decision_interval"),
    ]
    for kwargs, field in cases:
        with pytest.raises(marcopolo.ServiceError) as refused:
            marcopolo.env.parallel_env(server.address, FIGURE2, **kwargs)
        assert refused.value.field == field
    with pytest.raises(marcopolo.ServiceError) as refused:
        marcopolo.env.single_agent_env(server.address, FIGURE2, sensor=99)
    assert refused.value.field == "sensor" and "sensor: no sensor 99" in refused.value.message
    for kwargs, field in [(dict(window=-3), "window"), (dict(controlled=[-1]), r"controlled\[0\]")]:
        with pytest.raises(ValueError, match=field):
            marcopolo.env.parallel_env(server.address, FIGURE2, **kwargs)
    with pytest.raises(ValueError, match="full_control"):
        marcopolo.env.parallel_env(server.address, FIGURE2, full_control="yes")
    env = marcopolo.env.single_agent_env(server.address, FIGURE2)
    try:
        for seed in (-1, 2**64, 1.5):
            with pytest.raises(ValueError, match="seed"):
                env.reset(seed=seed)
    finally:
        env.close()
    with pytest.raises(ValueError, match="action_type"):
        marcopolo.env.parallel_env(server.address, FIGURE2, action_type="box")
    with pytest.raises(ValueError, match="^render_mode: expected None, 'human' or 'rgb_array', got 'video'$"):
        marcopolo.env.single_agent_env(server.address, FIGURE2, render_mode="video")
    with pytest.raises(ValueError, match="^server: .*a scenario file; give it as scenario="):
        marcopolo.env.parallel_env(str(FIGURE2))
    with pytest.raises(TypeError, match="^server: expected 'HOST:PORT' or 'local', got int$"):
        marcopolo.env.parallel_env(50051, FIGURE2)
    with pytest.raises(ValueError, match="scenario: cannot read"):
        marcopolo.env.parallel_env(server.address, SCENARIOS / "missing.toml")
    with marcopolo.Client([server.address, server.address]) as two:
        with pytest.raises(ValueError, match="one address"):
            two.create_game(FIGURE2)
    with marcopolo.Client(server.address) as client:
        assert client.health() == "SERVING"


def test_a_game_from_a_world_snapshot(server: Server) -> None:
    world = marcopolo.World.from_scenario(OPEN_FIELD)
    with marcopolo.Client(server.address, timeout=60) as client:
        with client.create_game(
            snapshot=world, settings_toml="[game]\nduration = 30.0\n", controlled=[2]
        ) as g:
            assert g.spaces.controlled == (2,) and g.spaces.duration == 30.0
            step = g.step({2: marcopolo.Action.STAY})
            assert step.observation.time == pytest.approx(g.spaces.dt)
            assert not step.truncated


def test_windows_too_large_for_every_sensor_are_refused_when_the_env_is_made(start_server) -> None:
    # Ten sensors at W = 255 send 13 MB a step; one sensor's fit in 8 MiB.
    small = start_server("--max-message-mib", "8")
    with pytest.raises(marcopolo.ServiceError) as refused:
        marcopolo.env.parallel_env(small.address, FIGURE2, window=255)
    assert refused.value.code.name == "RESOURCE_EXHAUSTED" and refused.value.field == "observation.window"
    marcopolo.env.parallel_env(small.address, FIGURE2, window=255, controlled=[0]).close()


def test_typed_settings_are_the_same_game_as_their_toml(server: Server) -> None:
    world = marcopolo.World.from_scenario(OPEN_FIELD)
    auto = {2: marcopolo.Action.AUTO}
    summaries = []
    with marcopolo.Client(server.address, timeout=60) as client:
        for form in (
            {
                "settings_toml": '[game]\nduration = 60.0\nstrategy = "random_walk"\n'
                + "[targets]\nspeed = [0.5, 0.9]\n"
            },
            {
                "settings": {
                    "game": {"duration": 60.0, "strategy": "random_walk"},
                    "targets": {"speed": [0.5, 0.9]},
                }
            },
        ):
            with client.create_game(snapshot=world, controlled=[2], decision_interval=10.0, **form) as g:
                while not (step := g.step(auto)).truncated:
                    pass
                summaries.append(step.summary)
        assert summaries[0] == summaries[1]
        assert summaries[0]["sim_time"] == 60.0 and summaries[0]["distance_per_sensor"][2] > 0
        with pytest.raises(ValueError, match=r"settings\.game\.speeed: unknown key"):
            client.create_game(snapshot=world, settings={"game": {"speeed": 3}})
        with pytest.raises(ValueError, match=r"settings\.game\.strategy: unknown value"):
            client.create_game(snapshot=world, settings={"game": {"strategy": "teleport"}})
        with pytest.raises(marcopolo.ServiceError) as refused:
            client.create_game(snapshot=world, settings={"game": {"dt": -1.0}})
        assert refused.value.field == "scenario.snapshot.settings.game.dt"


def test_events_carry_their_typed_detail(server: Server) -> None:
    with marcopolo.Client(server.address, timeout=60) as client:
        with client.create_game(FIGURE2, seed=1, controlled=[0], decision_interval=20.0) as g:
            events = []
            while not (step := g.step({0: marcopolo.Action.AUTO})).truncated:
                events += step.events
    kinds = {e.kind for e in events}
    assert {"detection", "deployment", "capture"} <= kinds
    for e in events:
        if e.kind == "detection":
            assert e.detail["observation"] in ("detected", "partial", "full")
            assert e.detail["position"] == pytest.approx(e.record["position"])
            assert e.detail["distinct"] == e.record["distinct"]
        elif e.kind == "deployment":
            assert e.detail["task"] == e.record["task"] and e.detail["task"] in ("investigate", "pursue")
        elif e.kind == "capture":
            assert e.detail["by_pursuer"] == e.record["by_pursuer"]
