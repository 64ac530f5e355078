"""marcopolo.env in the pipelines people train with: envs that pickle, copy
and fork as their settings (each copy its own game, none leaking games or
local servers), the Box observation, the AEC env, SuperSuit's vector envs
(PettingZoo's training tutorial, with 0 and 2 worker processes) and
Gymnasium's AsyncVectorEnv, each checked against the same seeds stepped one
env at a time."""

from __future__ import annotations

import copy
import gc
import multiprocessing
import os
import pickle
import signal
import time
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import supersuit
from conftest import Server
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import marcopolo
import marcopolo.env
from marcopolo.env import marcopolo_v0

FIGURE2 = Path(__file__).resolve().parents[3] / "scenarios" / "figure2.toml"
#: Steps of the tutorial pipeline: well within the first episode (1200 s at dt).
STEPS = 200


def assert_same(a: object, b: object, where: str = "") -> None:
    """Observations equal: Dicts, lists of them and arrays alike."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for key in a:
            assert_same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    else:
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=where)


def first_observations(env: marcopolo.env.MarcopoloParallelEnv, seed: int, steps: int = 3) -> list:
    """The observations of the episode `seed` under STAY (action 1)."""
    observations, _ = env.reset(seed=seed)
    seen = [observations]
    for _ in range(steps):
        observations, *_ = env.step({a: 1 for a in env.agents})
        seen.append(observations)
    return seen


# ---- envs that travel


def test_a_pickled_or_copied_env_is_the_same_settings_with_a_game_of_its_own(server: Server) -> None:
    env = marcopolo.env.parallel_env(server.address, FIGURE2, controlled=[0, 3], observation="box")
    try:
        env.reset(seed=11)
        copies = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env), copy.copy(env)]
        for other in copies:
            assert other is not env and other._session is not env._session
            assert other.possible_agents == env.possible_agents
            assert other.observation_space("sensor_0") == env.observation_space("sensor_0")
            # A copy has no episode until its own reset: the original's game stays the original's.
            with pytest.raises(RuntimeError, match="reset"):
                other.step({a: 1 for a in env.possible_agents})
        # The seed generator travels: the next unseeded episode is the same one.
        expected, _ = env.reset()
        for other in copies:
            observed, _ = other.reset()
            assert_same(observed, expected)
            assert other._session.game.id != env._session.game.id
        # Same seed, same episode, on separate games stepped in turn.
        assert_same(first_observations(copies[0], 4), first_observations(env, 4))
    finally:
        for e in [env, *locals().get("copies", [])]:
            e.close()


def test_the_single_agent_env_pickles_too(server: Server) -> None:
    env = marcopolo.env.single_agent_env(server.address, FIGURE2, sensor=2, decision_interval=5.0)
    try:
        env.reset(seed=8)
        twin = pickle.loads(pickle.dumps(env))
        assert twin.sensor == 2 and twin.observation_space == env.observation_space
        assert_same(twin.reset(seed=9)[0], env.reset(seed=9)[0])
        assert_same(twin.step(1)[0], env.step(1)[0])
        twin.close()
    finally:
        env.close()


def _forked_episode(env: marcopolo.env.MarcopoloParallelEnv, out: multiprocessing.Queue) -> None:
    """In a forked child: the inherited env refuses to step its parent's
    episode, then plays one of its own."""
    try:
        env.step({a: 1 for a in env.agents})
        out.put("stepped the parent's game")
        return
    except RuntimeError as e:
        refused = str(e)
    seen = first_observations(env, 21)
    env.close()
    out.put((refused, seen))


def test_a_forked_env_leaves_its_parents_game_and_plays_its_own(server: Server) -> None:
    env = marcopolo.env.parallel_env(server.address, FIGURE2, controlled=[1])
    try:
        env.reset(seed=5)
        env.step({"sensor_1": 1})
        parents_game = env._session.game.id
        context = multiprocessing.get_context("fork")
        out = context.Queue()
        child = context.Process(target=_forked_episode, args=(env, out))
        child.start()
        result = out.get(timeout=120)
        child.join(timeout=60)
        assert child.exitcode == 0
        refused, seen = result
        assert "copied into a new process" in refused
        # The parent's episode goes on, on its own game; the child's was its own.
        env.step({"sensor_1": 1})
        assert env._session.game.id == parents_game
        assert_same(seen, first_observations(env, 21))
    finally:
        env.close()


def test_envs_nobody_closes_close_their_games(start_server) -> None:
    small = start_server("--max-games", "2")
    template = marcopolo.env.parallel_env(small.address, FIGURE2, controlled=[0])
    try:
        # Each copy holds a game from its reset until it is collected; with
        # room for two, the sixth would be refused if any were kept.
        for seed in range(6):
            dropped = copy.deepcopy(template)
            dropped.reset(seed=seed)
            del dropped
            gc.collect()
        # A closed env holds nothing either, and closing again is a no-op.
        closed = copy.deepcopy(template)
        closed.reset(seed=7)
        closed.close()
        closed.close()
        both = [copy.deepcopy(template) for _ in range(2)]
        for e in both:
            e.reset(seed=1)
        for e in both:
            e.close()
    finally:
        template.close()


def _hold_a_local_server(out: multiprocessing.Queue) -> None:
    env = marcopolo.env.parallel_env(scenario=FIGURE2, controlled=[0])
    env.reset(seed=1)
    with marcopolo.Client() as client:
        out.put(client.local.process.pid)
    time.sleep(600)


def _gone(pid: int) -> bool:
    """The process exited (a zombie nobody reaped counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_a_killed_worker_leaves_no_local_server_running(method: str) -> None:
    context = multiprocessing.get_context(method)
    out = context.Queue()
    worker = context.Process(target=_hold_a_local_server, args=(out,))
    worker.start()
    try:
        server_pid = out.get(timeout=120)
        assert not _gone(server_pid)
        # SIGKILL: no finalizer, no atexit; the server sees its stdin close.
        os.kill(worker.pid, signal.SIGKILL)
        worker.join(timeout=30)
        end = time.monotonic() + 30
        while not _gone(server_pid) and time.monotonic() < end:
            time.sleep(0.1)
        assert _gone(server_pid), f"the worker's local server {server_pid} outlived it"
    finally:
        if worker.is_alive():
            worker.kill()


# ---- the Box observation


def test_box_observations_lie_in_their_space_and_convert_to_the_dict_and_back(server: Server) -> None:
    as_dict = marcopolo.env.parallel_env(server.address, FIGURE2, controlled=[0, 4], window=9)
    as_box = marcopolo.env.parallel_env(
        server.address, FIGURE2, controlled=[0, 4], window=9, observation="box"
    )
    try:
        space = as_box.observation_space("sensor_0")
        assert isinstance(space, gymnasium.spaces.Box) and space.dtype == np.float32
        assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
        game = as_box.game_spaces
        assert space.shape == (marcopolo.env.box.box_size(game),)
        episodes = (first_observations(as_dict, 3, 40), first_observations(as_box, 3, 40))
        for dicts, boxes in zip(*episodes, strict=True):
            for agent, box in boxes.items():
                assert space.contains(box), agent
                back = marcopolo.env.to_dict(box, game)
                for key in ("position", "scalars", "mode"):
                    assert_same(back[key], dicts[agent][key], key)
                np.testing.assert_allclose(back["window"], dicts[agent]["window"], rtol=1e-5, atol=1e-6)
                np.testing.assert_array_equal(marcopolo.env.to_box(dicts[agent], game), box)
        # Detections are counted in the Dict, squashed into [0, 1) in the Box.
        detections = game.channels.index("detections")
        counts = np.zeros((len(game.channels), 9, 9), np.float32)
        counts[detections, 4, 4] = 3.0
        made_up = {"window": counts, "position": game.low, "scalars": [0, 0, 0], "mode": 2}
        squashed = marcopolo.env.to_box(made_up, game)
        assert squashed[detections * 81 + 4 * 9 + 4] == pytest.approx(0.75)
        with pytest.raises(ValueError, match=r"box: expected shape"):
            marcopolo.env.to_dict(np.zeros(3, np.float32), game)
    finally:
        as_dict.close()
        as_box.close()


def test_an_unknown_observation_form_is_named(server: Server) -> None:
    with pytest.raises(ValueError, match=r"observation: expected 'dict' or 'box', got 'flat'"):
        marcopolo.env.parallel_env(server.address, FIGURE2, observation="flat")


# ---- PettingZoo's, SuperSuit's and Gymnasium's own checks


@pytest.mark.parametrize("observation", ["dict", "box"])
def test_the_aec_and_parallel_envs_pass_pettingzoos_tests(server: Server, observation: str) -> None:
    made = lambda: marcopolo_v0.parallel_env(  # noqa: E731
        server.address, FIGURE2, decision_interval=20.0, observation=observation
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        aec = marcopolo_v0.env(server.address, FIGURE2, decision_interval=20.0, observation=observation)
        try:
            api_test(aec, num_cycles=100)
        finally:
            aec.close()
        parallel = made()
        try:
            parallel_api_test(parallel, num_cycles=100)
        finally:
            parallel.close()
        parallel_seed_test(made)
    ours = [str(w.message) for w in caught if "pettingzoo" in w.filename or "marcopolo" in w.filename]
    if observation == "box":
        assert ours == [], ours


def test_the_aec_env_is_pettingzoos_conversion_of_the_parallel_one(server: Server) -> None:
    aec = marcopolo.env.env(server.address, FIGURE2, controlled=[0, 1], decision_interval=5.0)
    parallel = marcopolo.env.parallel_env(server.address, FIGURE2, controlled=[0, 1], decision_interval=5.0)
    try:
        aec.reset(seed=2)
        observations, _ = parallel.reset(seed=2)
        for _ in range(3):
            for agent in aec.agents:
                assert_same(aec.observe(agent), observations[agent], agent)
            for _ in list(aec.agents):
                aec.step(2)
            observations, *_ = parallel.step({a: 2 for a in parallel.agents})
        raw = marcopolo_v0.raw_env(server.address, FIGURE2, controlled=[0])
        assert isinstance(raw.unwrapped, marcopolo.env.MarcopoloParallelEnv)
        raw.close()
    finally:
        aec.close()
        parallel.close()


def test_supersuit_flattens_the_box_observation(server: Server) -> None:
    env = supersuit.flatten_v0(marcopolo_v0.parallel_env(server.address, FIGURE2, observation="box"))
    try:
        observations, _ = env.reset(seed=1)
        agent = env.agents[0]
        assert observations[agent].shape == env.observation_space(agent).shape
    finally:
        env.close()


def _seeded_actions(count: int, agents: int) -> np.ndarray:
    """Seeded random Discrete(10) actions, `count` steps of `agents` each."""
    return np.random.default_rng(2026).integers(0, 10, size=(count, agents))


@pytest.mark.parametrize("workers", [0, 2])
def test_pettingzoos_tutorial_pipeline_steps_the_same_games_as_one_env_at_a_time(
    server: Server, workers: int
) -> None:
    copies = 2
    make = lambda: marcopolo_v0.parallel_env(  # noqa: E731
        server.address, FIGURE2, controlled=[0, 2, 5], observation="box"
    )
    vec = supersuit.pettingzoo_env_to_vec_env_v1(make())
    vec = supersuit.concat_vec_envs_v1(vec, copies, num_cpus=workers, base_class="gymnasium")
    agents = 3
    actions = _seeded_actions(STEPS, copies * agents)
    try:
        observations, _ = vec.reset(seed=40)
        seen_obs, seen_rewards = [observations.copy()], []
        for step in range(STEPS):
            observations, rewards, terminations, truncations, _ = vec.step(actions[step])
            assert not np.any(terminations) and not np.any(truncations)
            seen_obs.append(observations.copy())
            seen_rewards.append(rewards.copy())
    finally:
        vec.close()
    # The same seeds, one env at a time: copy i plays seed 40 + i, its
    # agents in their order.
    for i in range(copies):
        env = make()
        try:
            observations, _ = env.reset(seed=40 + i)
            names = env.possible_agents
            rows = slice(i * agents, (i + 1) * agents)
            np.testing.assert_array_equal(seen_obs[0][rows], np.stack([observations[a] for a in names]))
            for step in range(STEPS):
                given = {a: int(actions[step][i * agents + k]) for k, a in enumerate(names)}
                observations, rewards, *_ = env.step(given)
                expected = np.stack([observations[a] for a in names])
                np.testing.assert_array_equal(seen_obs[step + 1][rows], expected, err_msg=f"step {step}")
                np.testing.assert_allclose(seen_rewards[step][rows], [rewards[a] for a in names], rtol=1e-6)
        finally:
            env.close()


def test_the_single_agent_env_passes_check_env_and_runs_in_an_async_vector_env(server: Server) -> None:
    made = lambda: marcopolo.env.single_agent_env(  # noqa: E731
        server.address, FIGURE2, sensor=1, decision_interval=5.0, observation="box"
    )
    env = made()
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()
    vec = gymnasium.vector.AsyncVectorEnv([made, made])
    actions = np.random.default_rng(7).integers(0, 10, size=(30, 2))
    try:
        observations, _ = vec.reset(seed=[60, 61])
        stepped = [observations]
        for step in range(30):
            observations, *_ = vec.step(actions[step])
            stepped.append(observations)
    finally:
        vec.close()
    for i in range(2):
        env = made()
        try:
            observation, _ = env.reset(seed=60 + i)
            np.testing.assert_array_equal(stepped[0][i], observation)
            for step in range(30):
                observation, *_ = env.step(int(actions[step][i]))
                np.testing.assert_array_equal(stepped[step + 1][i], observation, err_msg=f"step {step}")
        finally:
            env.close()
