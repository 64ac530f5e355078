"""The worlds the tests share: a small one built in Python, the same as a
scenario file, and the repository's bundled scenario."""

from __future__ import annotations

from pathlib import Path

from marcopolo import Detection, Sensor, Track, World

REPO = Path(__file__).resolve().parents[3]
FIGURE2 = REPO / "scenarios" / "figure2.toml"


#: The small world of these tests: a 100 m x 80 m area, one obstacle, one
#: comm zone, two UGVs and a UAV, coarse line space (quick).
AREA = [(0.0, 0.0), (100.0, 0.0), (100.0, 80.0), (0.0, 80.0)]
OBSTACLE = [(40.0, 10.0), (60.0, 10.0), (60.0, 30.0), (40.0, 30.0)]
ZONE = [(70.0, 50.0), (90.0, 50.0), (90.0, 70.0), (70.0, 70.0)]
SENSORS = [
    Sensor("ugv", (20.0, 20.0), radius=10.0, speed=2.5),
    Sensor("ugv", (80.0, 20.0), radius=10.0, speed=2.5),
    Sensor("uav", (50.0, 60.0), radius=18.0, speed=6.0),
]
TRACK = Track(
    target=1,
    detections=(
        Detection(0.0, (18.0, 22.0), sensor=0),
        Detection(10.0, (30.0, 30.0), sensor=2),
    ),
)


def small_world(sensors=SENSORS, cell=2.0, **overrides) -> World:
    """The small world, with other sensors, another cell or `overrides` of
    World's keyword arguments."""
    kwargs = dict(
        obstacles=[OBSTACLE],
        comm_zones=[ZONE],
        tracks=[TRACK],
        coverage={"k": 3, "n_theta": 90, "n_rho": 256},
        time=10.0,
    )
    kwargs.update(overrides)
    return World(AREA, cell, sensors, **kwargs)


#: The same world as a scenario file (for from_scenario / from_snapshot).
SMALL_WORLD_TOML = """
[area]
polygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 80.0], [0.0, 80.0]]
[grid]
cell = 2.0
[coverage]
k = 3
n_theta = 90
n_rho = 256
[[obstacles]]
polygon = [[40.0, 10.0], [60.0, 10.0], [60.0, 30.0], [40.0, 30.0]]
[[comm_zones]]
polygon = [[70.0, 50.0], [90.0, 50.0], [90.0, 70.0], [70.0, 70.0]]
[[sensors]]
kind = "ugv"
position = [20.0, 20.0]
radius = 10.0
speed = 2.5
[[sensors]]
kind = "ugv"
position = [80.0, 20.0]
radius = 10.0
speed = 2.5
[[sensors]]
kind = "uav"
position = [50.0, 60.0]
radius = 18.0
speed = 6.0
[[tracks]]
target = 1
detections = [{ t = 0.0, position = [18.0, 22.0], sensor = 0 },
              { t = 10.0, position = [30.0, 30.0], sensor = 2 }]
"""
