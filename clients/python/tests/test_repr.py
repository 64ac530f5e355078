"""The package's objects print as what they are, not as their values:
each array by dtype and shape (`float32 (3, 40, 50)`), so a repr of a
reply or an observation of millions of cells is one short line."""

from __future__ import annotations

import re

import numpy as np

import marcopolo
from marcopolo import Detection

from worlds import FIGURE2, TRACK, small_world

#: What NumPy's repr of an array starts with, and what values look like.
VALUES = re.compile(r"array\(|\[\s*-?\d+\.\d+|nan,")


def assert_short(text: str, limit: int = 400) -> None:
    assert not VALUES.search(text), text
    assert "\n" not in text and len(text) < limit, text


def test_fields_show_each_field_by_dtype_and_shape(client):
    fields = client.compute_fields(small_world(), gain=True, p_r=True, observation=True, ctarget=True)
    text = repr(fields)
    assert_short(text)
    assert text.startswith("Fields(backend='cpu', p_track_k=")
    for name, array in fields.fields.items():
        assert f"{name}={array.dtype} {tuple(array.shape)}" in text, text
    assert "observation=bool (3, 40, 50)" in text and "gain=float32 (3, 40, 50)" in text


def test_replies_show_their_arrays_by_dtype_and_shape(client):
    world = small_world()
    plan = client.plan_path(world, 0, (30.0, 40.0))
    text = repr(plan)
    assert_short(text)
    assert text.startswith("PathPlan(found=True, path=float32 (") and f"expansions={plan.expansions}" in text
    assert f"path=float32 {plan.path.shape}" in text
    deployment = client.deploy(world, TRACK.target)
    text = repr(deployment)
    assert_short(text)
    assert f"path=float32 {deployment.path.shape}, waypoints=float32 {deployment.waypoints.shape}" in text
    assert f"<{len(deployment.candidates)} candidates>" in text
    association = client.associate([TRACK], [Detection(12.0, (31.0, 31.0), sensor=1)])
    text = repr(association)
    assert_short(text)
    tracks = len(association.tracks)
    assert text == f"Association(tracks=<{tracks} tracks>, track=uint64 (1,), started=bool (1,))"


def test_game_observations_and_steps_show_windows_by_shape(client):
    with client.create_game(FIGURE2, controlled=[0, 3], window=16, decision_interval=10.0) as game:
        text = repr(game.observation)
        assert_short(text)
        assert "<2 sensors [0, 3], windows float32 (5, 16, 16)>" in text, text
        one = game.observation.sensors[3]
        text = repr(one)
        assert_short(text)
        assert text.startswith("SensorObservation(sensor=3, kind='") and "window=float32 (5, 16, 16)" in text
        step = game.step({0: marcopolo.Action.STAY, 3: marcopolo.Action.AUTO})
        text = repr(step)
        assert_short(text, limit=600)
        assert text.startswith("Step(observation=Observation(time=10,") and "summary=None" in text
        assert f"<{len(step.events)} events>" in text
    # The arrays themselves are untouched.
    assert isinstance(one.window, np.ndarray) and one.window.shape == (5, 16, 16)
