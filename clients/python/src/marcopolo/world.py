"""A world as the service takes it: `World` wraps one
`marcopolo.v1.WorldSnapshot`, built from Python values, read from a
snapshot file, or made from a scenario TOML by the binary's `snapshot`
command.

This module checks types and shapes only (a vertex is two numbers, a kind
is a known name); whether the world makes sense (a simple polygon, a
positive radius, a sensor on a free cell) is the server's to say, and it
says it naming the field (`ServiceError.field`). Units as in the proto:
metres, m/s, seconds, degrees."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from tempfile import TemporaryDirectory
from typing import Any, TypeAlias

from google.protobuf.internal.enum_type_wrapper import EnumTypeWrapper
from google.protobuf.message import DecodeError, Message

from ._proto import pb
from .binary import run_binary

#: A point of the world frame, m: `(x, y)`, any sequence of two numbers
#: (a NumPy array of two too).
PointLike: TypeAlias = Sequence[float]
#: A polygon: its vertices in order around the boundary, `[(x, y), ...]`
#: or an (n, 2) array.
PolygonLike: TypeAlias = Iterable[PointLike]
#: A proto section given as a dict of its field names (`{"k": 2}`) or as
#: the message itself (`marcopolo.v1.marcopolo_pb2.Coverage(k=2)`).
SectionLike: TypeAlias = Mapping[str, Any] | Message


@dataclass(frozen=True)
class Sensor:
    """One sensor; its id is its index in `World`'s sensor list.

    kind: "ugv" or "uav" (or the proto's `SensorKind` value).
    position: disc centre (x, y), m.
    radius: sensing radius, m.
    speed: top speed, m/s.
    mode: "sensing", "communicating", "investigating", "pursuing" or
        "avoiding_obstacles" (or the proto's `SensorMode`); None leaves it
        unset, which means sensing. Only `Client.deploy` reads it.
    """

    kind: str | int
    position: PointLike
    radius: float
    speed: float
    mode: str | int | None = None


@dataclass(frozen=True)
class Detection:
    """A target seen at time `t` (s) at `position` (x, y) m by sensor `sensor` (an id)."""

    t: float
    position: PointLike
    sensor: int


@dataclass(frozen=True)
class Track:
    """The detections of one target (`target`: its id), in time order."""

    target: int
    detections: Sequence[Detection] = field(default_factory=tuple)


class World:
    """A `marcopolo.v1.WorldSnapshot`, the whole input of every request.

    Build one from Python values (only the area, the cell and the sensors
    are required; every other section left out takes the scenario file's
    defaults), or load one with `from_snapshot` / `from_scenario`.

    Args:
        area: the game area's polygon, m.
        cell: side of the grid's square cells, m.
        sensors: the sensors, in id order.
        obstacles: convex polygons that block UGVs and targets.
        comm_zones: polygons that block every sensor.
        tracks: the team's tracks, at most one per target.
        inflation: `grid.inflation`, m; None leaves it unset (0).
        max_memory_mib: `grid.max_memory_mib`; None leaves it unset.
        coverage, reward, pursuit, investigation: the proto's `Coverage`,
            `RewardWeights`, `Pursuit` and `Investigation` sections, as a
            dict of field names (`coverage={"k": 2, "n_theta": 90}`; enums
            by their proto name, `{"strategy": "PURSUIT_STRATEGY_INTERCEPT"}`)
            or as the message; None leaves the section unset.
        time: the current time, s: not before any track's last detection
            (else the server refuses it, on `time`).
    """

    def __init__(
        self,
        area: PolygonLike,
        cell: float,
        sensors: Sequence[Sensor],
        *,
        obstacles: Iterable[PolygonLike] = (),
        comm_zones: Iterable[PolygonLike] = (),
        tracks: Iterable[Track] = (),
        inflation: float | None = None,
        max_memory_mib: int | None = None,
        coverage: SectionLike | None = None,
        reward: SectionLike | None = None,
        pursuit: SectionLike | None = None,
        investigation: SectionLike | None = None,
        time: float = 0.0,
    ) -> None:
        snapshot = pb.WorldSnapshot(
            area=_polygon(area, "area"),
            grid=pb.Grid(cell=_number(cell, "grid.cell")),
            time=_number(time, "time"),
        )
        if inflation is not None:
            snapshot.grid.inflation = _number(inflation, "grid.inflation")
        if max_memory_mib is not None:
            snapshot.grid.max_memory_mib = _integer(max_memory_mib, "grid.max_memory_mib")
        for i, polygon in enumerate(obstacles):
            snapshot.obstacles.append(_polygon(polygon, f"obstacles[{i}]"))
        for i, polygon in enumerate(comm_zones):
            snapshot.comm_zones.append(_polygon(polygon, f"comm_zones[{i}]"))
        for i, sensor in enumerate(sensors):
            snapshot.sensors.append(_sensor(sensor, f"sensors[{i}]"))
        for i, track in enumerate(tracks):
            snapshot.tracks.append(track_message(track, f"tracks[{i}]"))
        for name, message_type, values in (
            ("coverage", pb.Coverage, coverage),
            ("reward", pb.RewardWeights, reward),
            ("pursuit", pb.Pursuit, pursuit),
            ("investigation", pb.Investigation, investigation),
        ):
            if values is not None:
                getattr(snapshot, name).CopyFrom(_section(message_type, values, name))
        self._snapshot = snapshot

    @classmethod
    def from_proto(cls, snapshot: pb.WorldSnapshot) -> World:
        """The world of a `WorldSnapshot` message (copied)."""
        if not isinstance(snapshot, pb.WorldSnapshot):
            raise TypeError(f"snapshot: expected a marcopolo.v1.WorldSnapshot, got {type(snapshot).__name__}")
        world = cls.__new__(cls)
        world._snapshot = pb.WorldSnapshot()
        world._snapshot.CopyFrom(snapshot)
        return world

    @classmethod
    def from_bytes(cls, data: bytes) -> World:
        """The world of a binary `WorldSnapshot`."""
        snapshot = pb.WorldSnapshot()
        try:
            snapshot.ParseFromString(data)
        except DecodeError as e:
            raise ValueError(f"not a binary marcopolo.v1.WorldSnapshot: {e}") from e
        return cls.from_proto(snapshot)

    @classmethod
    def from_snapshot(cls, path: str | PathLike[str]) -> World:
        """The world in a snapshot file, as `marcopolo snapshot` writes them."""
        data = Path(path).read_bytes()
        try:
            return cls.from_bytes(data)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from e

    @classmethod
    def from_scenario(cls, path: str | PathLike[str]) -> World:
        """The world of a scenario TOML, through `marcopolo snapshot PATH`.

        The binary is `find_binary()`'s: `$MARCOPOLO_BIN`, else the one
        the wheel carries, else `marcopolo` on PATH. The
        scenario's game sections (`[targets]`, `[game]`, ...) are not part
        of a snapshot.

        Raises:
            BinaryError: no binary, or the command failed (for an invalid
                scenario its message names the field, from the binary's stderr).
        """
        with TemporaryDirectory(prefix="marcopolo-") as tmp:
            out = Path(tmp) / "world.binpb"
            run_binary("snapshot", str(path), "--out", str(out))
            return cls.from_snapshot(out)

    @property
    def snapshot(self) -> pb.WorldSnapshot:
        """A copy of the `WorldSnapshot` message."""
        copy = pb.WorldSnapshot()
        copy.CopyFrom(self._snapshot)
        return copy

    def to_bytes(self) -> bytes:
        """The binary `WorldSnapshot` (what `save` writes)."""
        return self._snapshot.SerializeToString(deterministic=True)

    def save(self, path: str | PathLike[str]) -> None:
        """Writes the binary `WorldSnapshot` to `path` (`*.binpb`)."""
        Path(path).write_bytes(self.to_bytes())

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, World):
            return NotImplemented
        return self._snapshot == other._snapshot

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        s = self._snapshot
        return (
            f"World(area of {len(s.area.vertices)} vertices, cell={s.grid.cell:g} m, "
            f"{len(s.sensors)} sensors, {len(s.obstacles)} obstacles, "
            f"{len(s.comm_zones)} comm zones, {len(s.tracks)} tracks, time={s.time:g} s)"
        )


def point(value: PointLike, name: str) -> pb.Point:
    """`value` as a `Point`; TypeError / ValueError naming `name` if it is not two numbers."""
    try:
        items = list(value)
    except TypeError:
        raise TypeError(f"{name}: expected a point (x, y), got {value!r}") from None
    if len(items) != 2:
        raise ValueError(f"{name}: expected a point (x, y), got {len(items)} numbers")
    return pb.Point(x=_number(items[0], f"{name}.x"), y=_number(items[1], f"{name}.y"))


def track_message(track: Track, name: str) -> pb.Track:
    """`track` as a `Track` message; errors name `name` and the detection."""
    if not isinstance(track, Track):
        raise TypeError(f"{name}: expected a marcopolo.Track, got {type(track).__name__}")
    message = pb.Track(target=_integer(track.target, f"{name}.target"))
    for i, detection in enumerate(track.detections):
        message.detections.append(detection_message(detection, f"{name}.detections[{i}]"))
    return message


def detection_message(detection: Detection, name: str) -> pb.Detection:
    """`detection` as a `Detection` message; errors name `name`."""
    if not isinstance(detection, Detection):
        raise TypeError(f"{name}: expected a marcopolo.Detection, got {type(detection).__name__}")
    return pb.Detection(
        t=_number(detection.t, f"{name}.t"),
        position=point(detection.position, f"{name}.position"),
        sensor=_integer(detection.sensor, f"{name}.sensor"),
    )


def _polygon(vertices: PolygonLike, name: str) -> pb.Polygon:
    try:
        items = list(vertices)
    except TypeError:
        raise TypeError(f"{name}: expected a polygon [(x, y), ...], got {vertices!r}") from None
    return pb.Polygon(vertices=[point(v, f"{name}.vertices[{i}]") for i, v in enumerate(items)])


def _sensor(sensor: Sensor, name: str) -> pb.Sensor:
    if not isinstance(sensor, Sensor):
        raise TypeError(f"{name}: expected a marcopolo.Sensor, got {type(sensor).__name__}")
    message = pb.Sensor(
        kind=_enum(sensor.kind, pb.SensorKind, "SENSOR_KIND_", f"{name}.kind"),
        position=point(sensor.position, f"{name}.position"),
        radius=_number(sensor.radius, f"{name}.radius"),
        speed=_number(sensor.speed, f"{name}.speed"),
    )
    if sensor.mode is not None:
        message.mode = _enum(sensor.mode, pb.SensorMode, "SENSOR_MODE_", f"{name}.mode")
    return message


def game_settings(settings: Mapping[str, Mapping[str, Any]] | pb.GameSettings) -> pb.GameSettings:
    """A `GameSettings` message from the game tables of a scenario file as a
    dict (`{"game": {"duration": 300, "strategy": "random_walk"},
    "targets": {"speed": [0.5, 1.0]}}`): ranges as [min, max], enum values
    by name; a key left out takes the file's default. The server checks the
    values; an unknown table or key is refused here, naming it."""
    if isinstance(settings, pb.GameSettings):
        return settings
    if not isinstance(settings, Mapping):
        raise TypeError(f"settings: expected a dict of tables, got {type(settings).__name__}")
    message = pb.GameSettings()
    tables = {f.name: f for f in message.DESCRIPTOR.fields}
    for table, values in settings.items():
        if table not in tables:
            raise ValueError(f"settings.{table}: unknown table (one of {', '.join(tables)})")
        if not isinstance(values, Mapping):
            raise TypeError(f"settings.{table}: expected a dict of keys, got {type(values).__name__}")
        section = getattr(message, table)
        section.SetInParent()
        keys = {f.name: f for f in section.DESCRIPTOR.fields}
        for key, value in values.items():
            name = f"settings.{table}.{key}"
            field = keys.get(key)
            if field is None:
                raise ValueError(f"{name}: unknown key (one of {', '.join(keys)})")
            if field.message_type is not None:
                lo, hi = _pair(value, name)
                getattr(section, key).CopyFrom(pb.Range(min=lo, max=hi))
            elif field.enum_type is not None:
                enum = field.enum_type
                prefix = enum.values[0].name.removesuffix("UNSPECIFIED")
                setattr(section, key, _enum(value, EnumTypeWrapper(enum), prefix, name))
            else:
                try:
                    setattr(section, key, value)
                except (TypeError, ValueError) as e:
                    raise type(e)(f"{name}: {e}") from None
    return message


def _pair(value: Any, name: str) -> tuple[float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"{name}: expected [min, max], got {value!r}")
    return _number(value[0], f"{name}[0]"), _number(value[1], f"{name}[1]")


def _section(message_type: type[Message], values: SectionLike, name: str) -> Message:
    if isinstance(values, message_type):
        return values
    if not isinstance(values, Mapping):
        raise TypeError(
            f"{name}: expected a dict of {message_type.DESCRIPTOR.full_name} fields, "
            f"got {type(values).__name__}"
        )
    try:
        return message_type(**values)
    except (ValueError, TypeError) as e:
        raise type(e)(f"{name}: {e}") from None


def _enum(value: str | int, enum_type: Any, prefix: str, name: str) -> Any:
    """A proto enum value from its short name ("ugv"), full name or number."""
    names = [n for n in enum_type.keys() if not n.endswith("_UNSPECIFIED")]
    short = ", ".join(n.removeprefix(prefix).lower() for n in names)
    if isinstance(value, str):
        full = value.upper() if value.upper().startswith(prefix) else prefix + value.upper()
        if full in names:
            return enum_type.Value(full)
    elif isinstance(value, int) and not isinstance(value, bool) and value in enum_type.values():
        return value
    raise ValueError(f"{name}: unknown value {value!r} (one of {short})")


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool):
        raise TypeError(f"{name}: expected a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected a number, got {value!r}") from None


def _integer(value: Any, name: str) -> int:
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise TypeError(f"{name}: expected an integer, got {value!r}")
    number = value.__index__()
    if number < 0:
        raise ValueError(f"{name}: must not be negative, got {number}")
    return number
