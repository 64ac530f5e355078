"""`Game`: one game held by a marcopolo server (the GameService), stepped
from Python; its actions, observations and events as plain Python and
NumPy values. `Client.create_game` makes one. `marcopolo.env` builds the
PettingZoo and Gymnasium environments on top of it; this module knows
nothing of either.

A game lives on the server that created it: its calls are never spread
over servers nor sent twice (a `Step` sent again would play a second
interval), so a call cut off in flight raises `ServiceError` and leaves
the game in a state only the server knows: create a new one."""

from __future__ import annotations

import enum
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ._default import DEFAULT
from ._plain import enum_name, plain
from ._proto import pb
from ._repr import Raw, array_text, described
from .errors import ServiceError

#: The window's channels, in order (the server sends the same list).
CHANNELS = ("free", "gain", "p_r", "others", "detections")


def kind_name(value: int) -> str:
    """A sensor kind's name ("ugv", "uav", ...) from its proto value, read
    from the proto's own enum (a kind newer than these stubs: "sensor_kind_<n>")."""
    return enum_name(pb.SensorKind.DESCRIPTOR, value)


def mode_name(value: int) -> str:
    """A sensor mode's name ("sensing", "avoiding_obstacles", ...)."""
    return enum_name(pb.SensorMode.DESCRIPTOR, value)


#: Sensor modes in the order of their proto values (SENSOR_MODE_SENSING =
#: 1, ...), read from the proto.
MODES = tuple(mode_name(v.number) for v in pb.SensorMode.DESCRIPTOR.values if v.number != 0)


class Direction(enum.IntEnum):
    """The eight MOVE directions, counter-clockwise from +x (east)."""

    EAST = 0
    NORTH_EAST = 1
    NORTH = 2
    NORTH_WEST = 3
    WEST = 4
    SOUTH_WEST = 5
    SOUTH = 6
    SOUTH_EAST = 7


@dataclass(frozen=True)
class Action:
    """One sensor's action for the next interval: `Action.AUTO` (the
    paper's planner decides), `Action.STAY`, `Action.move(direction)` (full
    speed), `Action.goto(x, y)` (A* over the kind's free cells; a point off
    them is refused by the server)."""

    kind: str
    direction: Direction | None = None
    goal: tuple[float, float] | None = None

    AUTO: ClassVar[Action]
    STAY: ClassVar[Action]

    @staticmethod
    def move(direction: int | Direction) -> Action:
        return Action("move", direction=Direction(int(direction)))

    @staticmethod
    def goto(x: float, y: float) -> Action:
        return Action("goto", goal=(float(x), float(y)))

    def message(self, sensor: int) -> pb.Action:
        if self.kind == "auto":
            return pb.Action(sensor=sensor, auto=pb.Auto())
        if self.kind == "stay":
            return pb.Action(sensor=sensor, stay=pb.Stay())
        if self.kind == "move":
            assert self.direction is not None
            return pb.Action(sensor=sensor, move=int(self.direction) + 1)
        if self.kind == "goto":
            assert self.goal is not None
            return pb.Action(sensor=sensor, goto=pb.Point(x=self.goal[0], y=self.goal[1]))
        raise ValueError(f"kind: expected auto, stay, move or goto, got {self.kind!r}")


Action.AUTO = Action("auto")
Action.STAY = Action("stay")


@dataclass(frozen=True)
class Spaces:
    """What a game's observations and actions are (CreateGame's answer)."""

    window: int
    channels: tuple[str, ...]
    cell: float
    nx: int
    ny: int
    origin: tuple[float, float]
    #: Every sensor's kind ("ugv", "uav"), by id.
    kinds: tuple[str, ...]
    dt: float
    duration: float
    steps_per_decision: int
    #: The controlled sensors, in the order observations list them.
    controlled: tuple[int, ...]
    #: The grid's bounding box: GOTO points outside it are never free.
    low: tuple[float, float]
    high: tuple[float, float]
    full_control: bool

    @classmethod
    def from_proto(cls, o: pb.ObservationSpace, a: pb.ActionSpace) -> Spaces:
        return cls(
            window=o.window,
            channels=tuple(o.channels),
            cell=o.cell,
            nx=o.nx,
            ny=o.ny,
            origin=(o.origin.x, o.origin.y),
            kinds=tuple(kind_name(k) for k in o.kinds),
            dt=o.dt,
            duration=o.duration,
            steps_per_decision=o.steps_per_decision,
            controlled=tuple(a.sensors),
            low=(a.min.x, a.min.y),
            high=(a.max.x, a.max.y),
            full_control=a.full_control,
        )


@dataclass(frozen=True)
class SensorObservation:
    """One controlled sensor's observation."""

    sensor: int
    kind: str
    mode: str
    #: (x, y) m, float32.
    position: np.ndarray
    radius: float
    speed: float
    #: (channels, W, W) float32, `[channel][row][col]`, row 0 the lowest y.
    window: np.ndarray
    #: The reward of the interval just played (0 at the start).
    reward: float

    def __repr__(self) -> str:
        return described(
            "SensorObservation",
            sensor=self.sensor,
            kind=self.kind,
            mode=self.mode,
            position=Raw(f"({self.position[0]:g}, {self.position[1]:g})"),
            radius=self.radius,
            speed=self.speed,
            window=self.window,
            reward=self.reward,
        )


@dataclass(frozen=True)
class Observation:
    """The controlled sensors' observations and the team's scalars."""

    time: float
    p_track_k: float
    area_coverage: float
    #: By sensor id, in `controlled` order.
    sensors: dict[int, SensorObservation]

    def __repr__(self) -> str:
        shape = next((array_text(s.window) for s in self.sensors.values()), "none")
        return described(
            "Observation",
            time=self.time,
            p_track_k=self.p_track_k,
            area_coverage=self.area_coverage,
            sensors=Raw(f"<{len(self.sensors)} sensors {list(self.sensors)}, windows {shape}>"),
        )

    @classmethod
    def from_proto(cls, o: pb.GameObservation, spaces: Spaces) -> Observation:
        listed = o.sensors
        shape = (len(listed), len(spaces.channels), spaces.window, spaces.window)
        # One copy of all the windows, which the caller may write to
        # (frombuffer's is read-only), in native byte order; each sensor's
        # window is one slice of it. (Measured in the env's step loop: about
        # 0.05 ms a step faster at W = 32 than one copy per sensor.)
        raw = [s.window_little_endian for s in listed]
        size = 4 * shape[1] * shape[2] * shape[3]
        if all(len(b) == size for b in raw):
            windows = np.frombuffer(b"".join(raw), dtype="<f4").astype(np.float32).reshape(shape)
        else:
            # Packed floats (or a window of the wrong size: reshape names it).
            windows = np.stack(
                [
                    (np.frombuffer(b, dtype="<f4") if b else np.asarray(s.window)).reshape(shape[1:])
                    for s, b in zip(listed, raw, strict=True)
                ]
            ).astype(np.float32, copy=False)
        positions = np.array([(s.position.x, s.position.y) for s in listed], np.float32).reshape(-1, 2)
        sensors = {}
        for s, window, position in zip(listed, windows, positions, strict=True):
            sensors[s.sensor] = SensorObservation(
                sensor=s.sensor,
                kind=kind_name(s.kind),
                mode=mode_name(s.mode),
                position=position,
                radius=s.radius,
                speed=s.speed,
                window=window,
                reward=s.reward,
            )
        return cls(time=o.time, p_track_k=o.p_track_k, area_coverage=o.area_coverage, sensors=sensors)


@dataclass(frozen=True)
class Event:
    """A detection, deployment, capture or escape of an interval."""

    kind: str
    t: float
    #: The detecting, deployed or capturing sensor; None for an escape.
    sensor: int | None
    target: int
    #: What else the event says, by kind: a detection's `position` [x, y],
    #: `distinct` and `observation` ("partial", ...); a deployment's `task`,
    #: `reward`, `candidates`, `waypoints` and `until`; a capture's
    #: `time_to_capture` and `by_pursuer`; nothing for an escape.
    detail: dict[str, Any]
    #: Deprecated: the event as `marcopolo sim --trace` writes it (read
    #: `detail`); {} from a server that no longer sends it.
    record: dict[str, Any]

    @classmethod
    def from_proto(cls, e: pb.GameEvent) -> Event:
        which = e.WhichOneof("detail")
        return cls(
            kind=enum_name(pb.GameEventKind.DESCRIPTOR, e.kind),
            t=e.t,
            sensor=e.sensor if e.HasField("sensor") else None,
            target=e.target,
            detail=plain(getattr(e, which)) if which else {},
            record=json.loads(e.record_json) if e.record_json else {},
        )


@dataclass(frozen=True)
class Step:
    """What one `Game.step` played."""

    observation: Observation
    #: The game has no terminal state of its own: always False.
    terminated: bool
    #: The game reached its duration; it takes no more steps.
    truncated: bool
    events: list[Event]
    #: dt steps played (fewer than `steps_per_decision` at the very end).
    steps: int
    #: Once truncated, the episode's summary (`marcopolo sim --json`'s,
    #: without its timing keys); else None.
    summary: dict[str, Any] | None

    def __repr__(self) -> str:
        return described(
            "Step",
            observation=Raw(repr(self.observation)),
            terminated=self.terminated,
            truncated=self.truncated,
            events=Raw(f"<{len(self.events)} events>"),
            steps=self.steps,
            summary=Raw("<set>" if self.summary is not None else "None"),
        )


Call = Callable[[Callable[..., Any], Any, Any], Any]


class Game:
    """A game on the server. Use it as a context manager or call `close`.

    Attributes:
        id: the server's id of the game.
        spaces: what its observations and actions are.
        observation: the observation at time 0.
    """

    def __init__(self, stub: Any, call: Call, reply: pb.CreateGameResponse) -> None:
        self._stub = stub
        self._call = call
        self.id = reply.game_id
        self.spaces = Spaces.from_proto(reply.observation_space, reply.action_space)
        self.observation = Observation.from_proto(reply.observation, self.spaces)
        self.summary: dict[str, Any] | None = None
        self._closed = False

    def step(self, actions: Mapping[int, Action], *, timeout: Any = DEFAULT) -> Step:
        """Plays one decision interval with one action per controlled sensor
        (by id)."""
        request = pb.StepRequest(
            game_id=self.id,
            actions=[action.message(sensor) for sensor, action in actions.items()],
        )
        reply = self._call(self._stub.Step, request, timeout)
        summary = plain(reply.summary) if reply.HasField("summary") else None
        if summary is not None:
            self.summary = summary
        return Step(
            observation=Observation.from_proto(reply.observation, self.spaces),
            terminated=reply.terminated,
            truncated=reply.truncated,
            events=[Event.from_proto(e) for e in reply.events],
            steps=reply.steps,
            summary=summary,
        )

    def render(self, width: int | None = None, *, timeout: Any = DEFAULT) -> np.ndarray:
        """The Figure 2 picture of the game now (its end once truncated):
        (height, width, 3) uint8 RGB, the top row first."""
        request = pb.RenderGameRequest(game_id=self.id, width=width)
        reply = self._call(self._stub.RenderGame, request, timeout)
        pixels = np.frombuffer(reply.rgb, dtype=np.uint8)
        return pixels.reshape(reply.height, reply.width, 3).copy()

    def close(self, *, timeout: Any = DEFAULT) -> dict[str, Any]:
        """Ends the game on the server (again: a no-op) and returns its
        summary as played."""
        if not self._closed:
            try:
                reply = self._call(self._stub.CloseGame, pb.CloseGameRequest(game_id=self.id), timeout)
            except ServiceError as e:
                # Closed by the server already (its idle timeout): gone either way.
                if e.code.name != "NOT_FOUND":
                    raise
                self._closed = True
                return self.summary or {}
            self._closed = True
            if reply.HasField("summary"):
                self.summary = plain(reply.summary)
        return self.summary or {}

    def __enter__(self) -> Game:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Game({self.id!r}, controlled={list(self.spaces.controlled)})"
