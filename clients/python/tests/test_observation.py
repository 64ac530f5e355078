"""Observation.from_proto on hand-made messages: little-endian windows and
packed floats decode to the same writable float32 arrays, per sensor, and a
window of the wrong size is an error (no server needed)."""

import numpy as np
import pytest

from marcopolo._proto import pb
from marcopolo.game import Observation, Spaces

CHANNELS = ("free", "gain", "p_r", "others", "detections")


def spaces(window: int) -> Spaces:
    return Spaces(
        window=window,
        channels=CHANNELS,
        cell=2.0,
        nx=10,
        ny=10,
        origin=(0.0, 0.0),
        kinds=("ugv", "uav"),
        dt=0.25,
        duration=100.0,
        steps_per_decision=4,
        controlled=(0, 1),
        low=(0.0, 0.0),
        high=(20.0, 20.0),
        full_control=False,
    )


def message(windows: list[np.ndarray], little_endian: list[bool]) -> pb.GameObservation:
    sensors = []
    for j, (w, le) in enumerate(zip(windows, little_endian, strict=True)):
        s = pb.SensorObservation(sensor=j, kind=1 + j % 2, mode=1, radius=5.0, speed=1.0, reward=0.5 * j)
        s.position.x, s.position.y = 1.5 + j, 2.5
        if le:
            s.window_little_endian = w.astype("<f4").tobytes()
        else:
            s.window.extend(w.ravel().tolist())
        sensors.append(s)
    return pb.GameObservation(time=3.0, p_track_k=0.25, area_coverage=0.5, sensors=sensors)


@pytest.mark.parametrize("little_endian", [[True, True], [False, False], [True, False]])
def test_windows_decode_per_sensor_whatever_the_encoding(little_endian):
    w = 3
    rng = np.random.default_rng(4)
    windows = [rng.random((len(CHANNELS), w, w), dtype=np.float32) for _ in little_endian]
    team = Observation.from_proto(message(windows, little_endian), spaces(w))
    assert (team.time, team.p_track_k, team.area_coverage) == (3.0, 0.25, 0.5)
    assert list(team.sensors) == [0, 1]
    for j, expected in enumerate(windows):
        s = team.sensors[j]
        assert s.window.dtype == np.float32 and s.window.shape == (len(CHANNELS), w, w)
        np.testing.assert_array_equal(s.window, expected)
        assert s.window.flags.writeable
        np.testing.assert_array_equal(s.position, np.array([1.5 + j, 2.5], np.float32))
        assert s.position.dtype == np.float32 and s.position.shape == (2,)
        assert (s.kind, s.mode, s.reward) == (("ugv", "uav")[j], "sensing", 0.5 * j)
    # Writing one sensor's window leaves the other's alone.
    team.sensors[0].window[:] = -1.0
    np.testing.assert_array_equal(team.sensors[1].window, windows[1])


def test_no_sensors_give_an_empty_observation():
    team = Observation.from_proto(pb.GameObservation(time=1.0), spaces(3))
    assert team.sensors == {}


def test_a_window_of_the_wrong_size_is_an_error():
    w = 3
    good = np.zeros((len(CHANNELS), w, w), np.float32)
    short = np.zeros((len(CHANNELS), w, w - 1), np.float32)
    with pytest.raises(ValueError):
        Observation.from_proto(message([good, short], [True, True]), spaces(w))


def test_a_kind_newer_than_the_stubs_is_named_not_an_index_error() -> None:
    # A third kind (the server's test-build kind, value 3): the kinds come
    # from the proto's enum, so an unknown value gets a name of its own.
    from marcopolo.game import kind_name, mode_name

    assert (kind_name(1), kind_name(2)) == ("ugv", "uav")
    assert kind_name(3) == "sensor_kind_3"
    assert mode_name(5) == "avoiding_obstacles"
    o = message([np.zeros((5, 3, 3), np.float32)], [True])
    o.sensors[0].kind = 3
    observed = Observation.from_proto(o, spaces(3))
    assert observed.sensors[0].kind == "sensor_kind_3"
