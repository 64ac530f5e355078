"""PlanPath, Deploy and Associate through the package: paths as (n, 2)
arrays whose length is the reply's, the Task enum for each of the three
cases, who may take a task (busy, mode), and detections filed into tracks."""

from __future__ import annotations

import numpy as np
import pytest

from marcopolo import Detection, Sensor, Task, Track
from marcopolo.v1 import marcopolo_pb2 as pb

from worlds import SENSORS, TRACK, small_world


def polyline_length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path.astype(np.float64), axis=0), axis=1).sum())


def test_plan_path_by_reward_and_by_length(client):
    world = small_world()
    by_reward = client.plan_path(world, 1, (30.0, 40.0))
    by_length = client.plan_path(world, 1, (30.0, 40.0), cost="length")
    for plan in (by_reward, by_length):
        assert plan.found and plan.expansions > 0
        assert plan.path.ndim == 2 and plan.path.shape[1] == 2
        assert tuple(plan.path[0]) == (81.0, 21.0) and tuple(plan.path[-1]) == (31.0, 41.0)
        assert plan.length == pytest.approx(polyline_length(plan.path), rel=1e-5)
    # By length: the cost is the length and no reward is summed; the
    # shortest path is never longer than the rewarded one.
    assert by_length.cost == pytest.approx(by_length.length, rel=1e-5) and by_length.reward == 0.0
    assert by_length.length <= by_reward.length + 1e-3
    assert by_reward.reward != 0.0


def test_task_enum_matches_the_proto():
    assert (Task.NONE, Task.INVESTIGATE, Task.PURSUE) == (pb.TASK_NONE, pb.TASK_INVESTIGATE, pb.TASK_PURSUE)


def test_deploy_investigates_a_track_seen_by_k_minus_1(client):
    d = client.deploy(small_world(), TRACK.target)
    assert d.task is Task.INVESTIGATE
    # Sensors 0 and 2 saw the target: only 1 may investigate it.
    assert [c.eligible for c in d.candidates] == [False, True, False]
    assert d.candidates[0].reason == "already detected this target"
    assert d.chosen == 1 and d.candidates[1].has_path
    assert tuple(d.path[0]) == (81.0, 21.0) and len(d.waypoints) > 0
    assert d.length == pytest.approx(polyline_length(d.path), rel=1e-5)


def test_deploy_takes_busy_sensors_and_modes_out(client):
    assert client.deploy(small_world(), TRACK.target, busy=[1]).chosen is None
    pursuing = list(SENSORS)
    pursuing[1] = Sensor("ugv", (80.0, 20.0), radius=10.0, speed=2.5, mode="pursuing")
    d = client.deploy(small_world(sensors=pursuing), TRACK.target)
    assert d.task is Task.INVESTIGATE and d.chosen is None and not d.candidates[1].eligible


def test_deploy_pursues_a_track_seen_by_k(client):
    seen_by_three = Track(TRACK.target, (*TRACK.detections, Detection(20.0, (42.0, 38.0), sensor=1)))
    d = client.deploy(small_world(tracks=[seen_by_three], time=20.0), TRACK.target)
    assert d.task is Task.PURSUE
    # A UAV does not capture: a UGV pursues.
    assert d.chosen in (0, 1) and d.candidates[2].reason == "its kind does not capture"
    assert len(d.path) > 0 and len(d.waypoints) > 0


def test_deploy_gives_no_task_below_k_minus_1(client):
    d = client.deploy(small_world(coverage={"k": 4}), TRACK.target)
    assert d.task is Task.NONE and d.chosen is None and d.candidates == ()


def test_associate_extends_a_track_and_starts_another(client):
    on_the_line = Detection(20.0, (42.0, 38.0), sensor=1)
    far_away = Detection(20.0, (90.0, 75.0), sensor=0)
    a = client.associate([TRACK], [on_the_line, far_away], gate={"target_speed_max": 2.0})
    assert a.track.tolist() == [1, 2] and a.started.tolist() == [False, True]
    assert [t.target for t in a.tracks] == [1, 2]
    assert a.tracks[0].detections[-1] == Detection(20.0, (42.0, 38.0), 1)
    assert len(a.tracks[1].detections) == 1
