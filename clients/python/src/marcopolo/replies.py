"""The service's replies as Python values: fields as NumPy arrays with the
grid's cell centres, paths and waypoints as (n, 2) arrays, the task as an
enum. Each reply type has a `from_proto` that reads the response message;
nothing here talks to the network (that is `client`).

Arrays follow the proto: fields are row-major with cells last, so
`fields.gain[j, iy, ix]` is sensor j's gain in the cell whose centre is
`(fields.x[ix], fields.y[iy])`. Positions are float32, as the proto's
`float`s (so they compare exactly with the centres)."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._proto import pb
from ._repr import Raw, described
from .world import Detection, Track


class Task(enum.IntEnum):
    """What a track needs (the proto's `Task`)."""

    #: Fewer than k-1 sensors saw it: nothing to do.
    NONE = pb.TASK_NONE
    #: Seen by k-1 of k sensors: a sensor goes to get the k-th detection.
    INVESTIGATE = pb.TASK_INVESTIGATE
    #: Seen by k sensors: a UGV pursues it.
    PURSUE = pb.TASK_PURSUE


def field_names() -> tuple[str, ...]:
    """The fields a `ComputeFields` reply can hold ("gain", "p_r", ...),
    read from the proto: its reply's `Field` members, in order."""
    return tuple(
        f.name
        for f in pb.ComputeFieldsResponse.DESCRIPTOR.fields
        if f.message_type is not None and f.message_type.full_name == "marcopolo.v1.Field"
    )


@dataclass(frozen=True, eq=False)
class Fields:
    """A `ComputeFields` reply.

    Attributes:
        backend: the field backend that computed them ("cpu", "gpu").
        p_track_k: P_S^k, the probability that a track is covered k times.
        area_coverage: the share of the area inside some sensor's disc.
        nx, ny: columns and rows of the grid over the area's bounding box.
        cell: the cells' side, m.
        origin: the bounding box's lower-left corner (x, y), m.
        x: float32 (nx,): the cell centres' x, `x[ix] = origin.x + (ix + 1/2) cell`.
        y: float32 (ny,): the cell centres' y, `y[iy] = origin.y + (iy + 1/2) cell`.
        fields: every field the reply holds, by name, as NumPy arrays of
            their shape and dtype (float32, or bool for a mask); each is also
            an attribute (`fields.gain`), None when it was not asked for:
        gain: float32 (n_sensors, ny, nx): G_j, the change of P_S^k were
            sensor j in that cell; NaN off the sensor's free cells.
        p_r: float32 (n_tracks, n_sensors, ny, nx): P_R per track and sensor,
            in [0, 1].
        observation: bool (n_sensors, ny, nx): the observation cells.
        ctarget: bool (n_tracks, n_sensors, ny, nx): C-target membership.
    """

    backend: str
    p_track_k: float
    area_coverage: float
    nx: int
    ny: int
    cell: float
    origin: tuple[float, float]
    x: np.ndarray
    y: np.ndarray
    fields: dict[str, np.ndarray]

    def __getattr__(self, name: str) -> np.ndarray | None:
        # Only for names not found as attributes: the reply's fields.
        if name in field_names():
            return self.fields.get(name)
        raise AttributeError(f"{type(self).__name__!r} has no attribute {name!r}")

    @classmethod
    def from_proto(cls, reply: pb.ComputeFieldsResponse) -> Fields:
        """Reads a `ComputeFieldsResponse`; ValueError if a field's values
        do not fill its shape."""
        cell = np.float32(reply.cell)
        # The grid's own arithmetic (src/grid: origin + (i + 0.5) * cell,
        # all in f32), so that the centres equal the server's bit for bit.
        x = np.float32(reply.origin.x) + (np.arange(reply.nx, dtype=np.float32) + np.float32(0.5)) * cell
        y = np.float32(reply.origin.y) + (np.arange(reply.ny, dtype=np.float32) + np.float32(0.5)) * cell
        fields = {}
        for name in field_names():
            if reply.HasField(name):
                field = getattr(reply, name)
                values = field_array(field, name)
                # A mask travels as 0 and 1 (a server that predates `dtype`
                # sends none: its masks are the proto's observation and ctarget).
                mask = field.dtype == "bool" or (not field.dtype and name in ("observation", "ctarget"))
                fields[name] = values != 0 if mask else values
        return cls(
            backend=reply.backend,
            p_track_k=reply.p_track_k,
            area_coverage=reply.area_coverage,
            nx=reply.nx,
            ny=reply.ny,
            cell=float(cell),
            origin=(reply.origin.x, reply.origin.y),
            x=x,
            y=y,
            fields=fields,
        )

    def __repr__(self) -> str:
        # Each field by dtype and shape, never its values.
        shapes = ", ".join(f"{name}={a.dtype} {tuple(a.shape)}" for name, a in self.fields.items())
        return (
            f"Fields(backend={self.backend!r}, p_track_k={self.p_track_k:.6g}, "
            f"area_coverage={self.area_coverage:.6g}, grid {self.nx}x{self.ny} of "
            f"{self.cell:g} m, {shapes})"
        )


def field_array(field: pb.Field, name: str) -> np.ndarray:
    """A `Field` as a float32 array of its shape (row-major).

    Its values come in one of two encodings, `values` (packed floats) or
    `little_endian_values` (bytes); a field with both is refused, as the
    Rust client refuses it, since no reading of it would be the server's.
    """
    shape = tuple(field.shape)
    if field.little_endian_values and len(field.values):
        raise ValueError(f"{name}: both values and little_endian_values are set")
    if field.little_endian_values:
        raw = field.little_endian_values
        if len(raw) % 4:
            raise ValueError(f"{name}: little_endian_values take {len(raw)} bytes, not 4 per value")
        # A copy, native order: writable, and independent of the message.
        values = np.frombuffer(raw, dtype="<f4").astype(np.float32)
    else:
        values = _packed_floats(field)
    if values.size != math.prod(shape):
        raise ValueError(f"{name}: {values.size} values do not fill the shape {shape}")
    return values.reshape(shape)


#: The field number of `Field.values` (packed floats).
VALUES = 2


def _packed_floats(field: pb.Field) -> np.ndarray:
    """`field.values` as a float32 array, read from its wire form.

    Reading the repeated field element by element costs a Python float per
    value (over a second for 16 M); its packed encoding is the array
    itself, little-endian, so the values are taken from there instead.
    """
    data = field.SerializeToString()
    chunks, pos = [], 0
    while pos < len(data):
        key, pos = _varint(data, pos)
        number, wire = key >> 3, key & 7
        if wire == 2:  # length-delimited: packed `shape`, packed `values`, or the bytes
            length, pos = _varint(data, pos)
            if number == VALUES:
                if length % 4:
                    raise ValueError(f"a marcopolo.v1.Field's values take {length} bytes, not 4 per value")
                chunks.append(np.frombuffer(data, dtype="<f4", count=length // 4, offset=pos))
            pos += length
        elif wire == 5:  # one unpacked float
            if number == VALUES:
                chunks.append(np.frombuffer(data, dtype="<f4", count=1, offset=pos))
            pos += 4
        elif wire == 0:  # one unpacked varint (a `shape` entry)
            _, pos = _varint(data, pos)
        elif wire == 1:
            pos += 8
        else:
            raise ValueError(f"unexpected wire type {wire} in a marcopolo.v1.Field")
    if not chunks:
        return np.empty(0, dtype=np.float32)
    # One copy, native order: writable, and independent of `data`.
    return np.concatenate(chunks).astype(np.float32, copy=False)


def _varint(data: bytes, pos: int) -> tuple[int, int]:
    value, shift = 0, 0
    while True:
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        if byte < 0x80:
            return value, pos
        shift += 7


def points(message_points: Any) -> np.ndarray:
    """Repeated `Point`s as a float32 (n, 2) array of (x, y)."""
    return np.array([(p.x, p.y) for p in message_points], dtype=np.float32).reshape(-1, 2)


@dataclass(frozen=True, eq=False)
class PathPlan:
    """A `PlanPath` reply.

    Attributes:
        found: whether A* reached the goal.
        path: float32 (n, 2): cell centres from the sensor's cell to the goal's, m.
        cost: the sum of the A* edge costs (by length: the length, m).
        reward: the sum of R along the path (0 when planned by length).
        length: the path's length, m.
        expansions: the cells the search expanded.
    """

    found: bool
    path: np.ndarray
    cost: float
    reward: float
    length: float
    expansions: int

    def __repr__(self) -> str:
        return described(
            "PathPlan",
            found=self.found,
            path=self.path,
            cost=self.cost,
            reward=self.reward,
            length=self.length,
            expansions=self.expansions,
        )

    @classmethod
    def from_proto(cls, reply: pb.PlanPathResponse) -> PathPlan:
        """Reads a `PlanPathResponse`."""
        return cls(
            found=reply.found,
            path=points(reply.path),
            cost=reply.cost,
            reward=reply.reward,
            length=reply.length,
            expansions=reply.expansions,
        )


@dataclass(frozen=True)
class Candidate:
    """One sensor as a `Deploy` candidate: whether it could take the task
    (`eligible`), whether it has a path to a feasible goal (`has_path`),
    the reward of that path, and why not (`reason`, "" otherwise)."""

    sensor: int
    eligible: bool
    has_path: bool
    reward: float
    reason: str


@dataclass(frozen=True, eq=False)
class Deployment:
    """A `Deploy` reply.

    Attributes:
        task: what the track needs.
        chosen: the sensor that takes it, or None (no candidate has a path,
            or the task is NONE).
        path: float32 (n, 2): the chosen sensor's path, cell centres, m.
        waypoints: float32 (m, 2): after the path, the investigation's sweep
            or the pursuit strategy's waypoints, m.
        reward: the sum of R along the path.
        length: the path's length, m.
        candidates: every sensor by id (empty for NONE).
    """

    task: Task
    chosen: int | None
    path: np.ndarray
    waypoints: np.ndarray
    reward: float
    length: float
    candidates: tuple[Candidate, ...]

    def __repr__(self) -> str:
        return described(
            "Deployment",
            task=self.task,
            chosen=self.chosen,
            path=self.path,
            waypoints=self.waypoints,
            reward=self.reward,
            length=self.length,
            candidates=Raw(f"<{len(self.candidates)} candidates>"),
        )

    @classmethod
    def from_proto(cls, reply: pb.DeployResponse) -> Deployment:
        """Reads a `DeployResponse`."""
        return cls(
            task=Task(reply.task),
            chosen=reply.chosen if reply.HasField("chosen") else None,
            path=points(reply.path),
            waypoints=points(reply.waypoints),
            reward=reply.reward,
            length=reply.length,
            candidates=tuple(
                Candidate(c.sensor, c.eligible, c.has_path, c.reward, c.reason) for c in reply.candidates
            ),
        )


@dataclass(frozen=True, eq=False)
class Association:
    """An `Associate` reply.

    Attributes:
        tracks: every track by id: those given, extended, and those started.
        track: uint64 (n,): per detection sent, in order, the id of its track.
        started: bool (n,): per detection sent, whether it started that track.
    """

    tracks: tuple[Track, ...]
    track: np.ndarray
    started: np.ndarray

    def __repr__(self) -> str:
        return described(
            "Association", tracks=Raw(f"<{len(self.tracks)} tracks>"), track=self.track, started=self.started
        )

    @classmethod
    def from_proto(cls, reply: pb.AssociateResponse) -> Association:
        """Reads an `AssociateResponse`."""
        return cls(
            tracks=tuple(
                Track(
                    target=t.target,
                    detections=tuple(
                        Detection(d.t, (d.position.x, d.position.y), d.sensor) for d in t.detections
                    ),
                )
                for t in reply.tracks
            ),
            track=np.array(reply.track, dtype=np.uint64),
            started=np.array(reply.started, dtype=bool),
        )
