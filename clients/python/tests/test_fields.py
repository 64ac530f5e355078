"""ComputeFields through the package: the arrays' shapes, types and
ranges, the cell centres, properties the fields must have (NaN exactly
off a sensor's free cells, observation cells where P_R passes epsilon),
and the same fields for the same world however it was made."""

from __future__ import annotations

import math

import numpy as np
import pytest

import marcopolo
from marcopolo import Sensor, World

from worlds import AREA, OBSTACLE, SMALL_WORLD_TOML, ZONE, small_world

NX, NY = 50, 40  # the small world: 100 m x 80 m in 2 m cells


def every_field(client: marcopolo.Client, world: World) -> marcopolo.Fields:
    return client.compute_fields(world, gain=True, p_r=True, observation=True, ctarget=True)


def inside(polygon, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(ny, nx) mask of the centres strictly inside an axis-aligned rectangle."""
    (x0, y0), (x1, y1) = polygon[0], polygon[2]
    return ((x > x0) & (x < x1))[None, :] & ((y > y0) & (y < y1))[:, None]


def test_fields_have_the_documented_shapes_types_and_ranges(client):
    f = every_field(client, small_world())
    assert f.backend == "cpu"
    assert (f.nx, f.ny, f.cell, f.origin) == (NX, NY, 2.0, (0.0, 0.0))
    assert f.gain.shape == (3, NY, NX) and f.gain.dtype == np.float32
    assert f.p_r.shape == (1, 3, NY, NX) and f.p_r.dtype == np.float32
    assert f.observation.shape == (3, NY, NX) and f.observation.dtype == np.bool_
    assert f.ctarget.shape == (1, 3, NY, NX) and f.ctarget.dtype == np.bool_
    assert 0.0 <= f.p_track_k <= 1.0 and 0.0 < f.area_coverage <= 1.0
    gain = f.gain[np.isfinite(f.gain)]
    assert gain.size > 0 and np.all(np.abs(gain) <= 1.0)
    p_r = f.p_r[np.isfinite(f.p_r)]
    assert p_r.size > 0 and np.all((p_r >= 0.0) & (p_r <= 1.0)) and p_r.max() > 0.0


def test_only_the_fields_asked_for_come_back(client):
    f = client.compute_fields(small_world(), gain=False)
    assert f.gain is None and f.p_r is None and f.observation is None and f.ctarget is None
    assert 0.0 <= f.p_track_k <= 1.0


def test_cell_centres_are_the_grids(client):
    f = client.compute_fields(small_world(), gain=False)
    assert f.x.dtype == np.float32 and f.y.dtype == np.float32
    np.testing.assert_array_equal(f.x, np.arange(NX, dtype=np.float32) * 2 + 1)
    np.testing.assert_array_equal(f.y, np.arange(NY, dtype=np.float32) * 2 + 1)


def test_a_planned_path_runs_over_the_cell_centres(client):
    world = small_world()
    f = client.compute_fields(world, gain=False)
    plan = client.plan_path(world, 0, (90.0, 10.0), cost="length")
    assert plan.found and plan.path.shape[1] == 2 and plan.path.dtype == np.float32
    # Every point is a centre, exactly: the centres' arithmetic is the grid's.
    assert np.isin(plan.path[:, 0], f.x).all() and np.isin(plan.path[:, 1], f.y).all()
    # It starts in the cell of sensor 0, at (20, 20), and ends in the goal's.
    assert tuple(plan.path[0]) == (f.x[10], f.y[10])
    assert tuple(plan.path[-1]) == (f.x[45], f.y[5])


def test_gain_and_p_r_are_nan_exactly_off_each_sensors_free_cells(client):
    f = every_field(client, small_world())
    obstacle, zone = inside(OBSTACLE, f.x, f.y), inside(ZONE, f.x, f.y)
    assert obstacle.any() and zone.any()
    # UGVs (sensors 0, 1): obstacles and zones block; the UAV (2): zones only.
    # No centre lies on an edge (edges at even metres, centres at odd).
    for j, blocked in ((0, obstacle | zone), (1, obstacle | zone), (2, zone)):
        np.testing.assert_array_equal(np.isnan(f.gain[j]), blocked, err_msg=f"gain of sensor {j}")
        np.testing.assert_array_equal(np.isnan(f.p_r[0, j]), blocked, err_msg=f"p_r of sensor {j}")


def test_observation_cells_are_where_p_r_passes_epsilon(client):
    # The one track was seen by 2 of k = 3 sensors: partially observed, so
    # its observation cells are the free cells where P_R > epsilon (0.2).
    f = every_field(client, small_world())
    expected = f.p_r[0] > np.float32(0.2)
    assert expected.any()
    np.testing.assert_array_equal(f.observation, expected)


def test_a_world_of_an_area_a_cell_and_sensors_is_enough(client):
    world = World(AREA, 2.0, [Sensor("ugv", (50.0, 40.0), radius=10.0, speed=2.0)])
    f = every_field(client, world)
    assert f.gain.shape == (1, NY, NX) and f.p_r.shape == (0, 1, NY, NX)
    # k defaults to 3: one sensor never covers a track three times.
    assert f.p_track_k == 0.0
    # Area coverage: the disc's share of the area, within the grid's error.
    assert f.area_coverage == pytest.approx(math.pi * 10.0**2 / (100.0 * 80.0), rel=0.05)
    once = client.compute_fields(
        World(AREA, 2.0, [Sensor("ugv", (50.0, 40.0), radius=10.0, speed=2.0)], coverage={"k": 1}),
        gain=False,
    )
    assert once.p_track_k > 0.0


def test_the_same_world_from_python_a_scenario_and_a_snapshot_gives_the_same_fields(client, tmp_path):
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL_WORLD_TOML)
    from_scenario = World.from_scenario(scenario)
    from_scenario.save(tmp_path / "small.binpb")
    from_snapshot = World.from_snapshot(tmp_path / "small.binpb")
    assert from_snapshot == from_scenario

    python = every_field(client, small_world())
    for world in (from_scenario, from_snapshot):
        other = every_field(client, world)
        assert other.p_track_k == python.p_track_k
        assert other.area_coverage == python.area_coverage
        for name in ("gain", "p_r", "observation", "ctarget"):
            np.testing.assert_array_equal(getattr(other, name), getattr(python, name), err_msg=name)


def test_large_fields_decode_exactly():
    # The wire-form reader against protobuf's own element-by-element view,
    # NaN and signed zero included, with the values split over two chunks.
    from marcopolo.replies import field_array
    from marcopolo.v1 import marcopolo_pb2 as pb

    values = np.random.default_rng(7).standard_normal(3 * 5 * 7).astype(np.float32)
    values[[0, 4, 11]] = [np.nan, -0.0, np.inf]
    field = pb.Field(shape=[3, 5, 7], values=values.tolist())
    twice = pb.Field.FromString(field.SerializeToString() + pb.Field(values=[1.5]).SerializeToString())
    got = field_array(field, "gain")
    assert got.shape == (3, 5, 7) and got.flags.writeable
    np.testing.assert_array_equal(got.ravel(), np.asarray(field.values, dtype=np.float32))
    assert np.signbit(got.ravel()[4])
    with pytest.raises(ValueError, match="gain: 106 values do not fill the shape"):
        field_array(twice, "gain")


def test_little_endian_bytes_decode_like_floats():
    from marcopolo.replies import field_array
    from marcopolo.v1 import marcopolo_pb2 as pb

    values = np.array([1.5, np.nan, -0.0, 3.25e-7, -np.inf, 7.0], dtype="<f4")
    got = field_array(pb.Field(shape=[2, 3], little_endian_values=values.tobytes()), "p_r")
    assert got.shape == (2, 3) and got.dtype == np.float32
    np.testing.assert_array_equal(got.ravel(), values)
    assert np.signbit(got.ravel()[2])
    with pytest.raises(ValueError, match="p_r: little_endian_values take 3 bytes, not 4 per value"):
        field_array(pb.Field(shape=[1], little_endian_values=b"abc"), "p_r")
    both = pb.Field(shape=[2], values=[1.0], little_endian_values=values[:1].tobytes())
    with pytest.raises(ValueError, match="gain: both values and little_endian_values are set"):
        field_array(both, "gain")
