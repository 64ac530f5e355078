"""`Client`: the marcopolo.v1 FieldService, the GameService's CreateGame
(the `Game` it answers steps the game) and gRPC health over one channel,
with a default deadline, an optional bearer token, and errors raised as
`ServiceError` (`NoServerError` when nothing answers at the address).
Requests are built from `World`s and replies returned as `replies` types;
the channel itself is `channel`'s; `Client()` without an address talks to
the process's local server (`local`)."""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import Any, TypeVar

import grpc
import numpy as np
from grpc_health.v1 import health_pb2, health_pb2_grpc

from . import local
from ._default import DEFAULT
from ._proto import pb, rpc
from .channel import RETRY_POLICY, Endpoint, open_channel, parse_address
from .errors import NoServerError, ServiceError
from .game import Game
from .replies import Association, Deployment, Fields, PathPlan, field_names
from .world import Detection, Track, World, detection_message, game_settings, point, track_message

Reply = TypeVar("Reply")


_PATH_COSTS = {"reward": pb.PATH_COST_REWARD, "length": pb.PATH_COST_LENGTH}

#: Tries of a call that met UNAVAILABLE after gRPC's own retries (see
#: `Client._call`), and the first pause between them (growing by the
#: multiplier): the retry policy of the service config both clients load.
_ATTEMPTS = int(RETRY_POLICY["maxAttempts"])
_FIRST_BACKOFF_S = float(RETRY_POLICY["initialBackoff"].removesuffix("s"))
_MULTIPLIER = float(RETRY_POLICY["backoffMultiplier"])
_MAX_BACKOFF_S = float(RETRY_POLICY["maxBackoff"].removesuffix("s"))

#: grpcio's words for a connection that was never made: the TCP connect
#: failed (refused, unreachable, timed out) or the name did not resolve. A
#: refused TLS handshake ("Ssl handshake failed", "Socket closed") is not
#: that: something listens there.
_NEVER_CONNECTED = re.compile(r"Failed to connect to remote host|DNS resolution failed")

#: How long a failed call's client waits for its channel to connect before
#: calling a passed deadline "no server" (see `Client._connects`).
_READY_PROBE_S = 1.0

#: What `address` may say for the process's local server.
LOCAL = "local"


class Client:
    """A client of one marcopolo server, or of several.

    Args:
        address: `HOST:PORT`, optionally after `http://` or `https://`; or
            a list of them, over which calls are spread round robin (a call
            that meets a server going away is retried on another). None
            (the default) or "local": the process's local server, a
            `marcopolo serve` started on loopback on first use and shared
            by every such client until the interpreter exits
            (`marcopolo.local_server` makes one of your own).
        server: the same as `address`, by the name the environments use
            (`Client(server="local")`); give one or the other.
        ca_file: PEM roots to check the server's certificate against
            (implies TLS); with `https://` and no `ca_file`, the system's.
        client_cert_file, client_key_file: PEM certificate and key for
            mutual TLS.
        token: sent as `authorization: Bearer TOKEN` on every call.
        timeout: the default deadline of a call, s; None for none. Every
            method takes `timeout=` to override it for one call. A call
            past its deadline raises `ServiceError` with DEADLINE_EXCEEDED.

    When nothing answers at the address (refused, no such host, or no
    connection before the deadline) a call raises `NoServerError`: `no
    marcopolo server at ADDR — start `marcopolo serve`, or use
    server="local"`.

    Use it as a context manager, or call `close` (which leaves the shared
    local server running for the other clients).

    Attributes:
        local: the `LocalServer` this client talks to, or None.
    """

    def __init__(
        self,
        address: str | Sequence[str] | None = None,
        *,
        server: str | Sequence[str] | None = None,
        ca_file: str | PathLike[str] | None = None,
        client_cert_file: str | PathLike[str] | None = None,
        client_key_file: str | PathLike[str] | None = None,
        token: str | None = None,
        timeout: float | None = None,
    ) -> None:
        if server is not None:
            if address is not None:
                raise ValueError("address, server: give one or the other (they name the same thing)")
            address = server
        self.local: local.LocalServer | None = None
        if address is None or address == LOCAL:
            if any(f is not None for f in (ca_file, client_cert_file, client_key_file)):
                raise ValueError(
                    "ca_file, client_cert_file, client_key_file: the local server is plaintext on loopback"
                )
            self.local = local.shared()
            address = self.local.address
        if isinstance(address, str):
            endpoints = [parse_address(address, "address")]
        else:
            endpoints = [parse_address(a, f"address[{i}]") for i, a in enumerate(address)]
            if not endpoints:
                raise ValueError("address: the list is empty")
        if token is not None and (not isinstance(token, str) or not token or any(c in token for c in "\r\n")):
            raise ValueError("token: must be a non-empty string on one line")
        self._timeout = _checked_timeout(timeout, "timeout")
        self._endpoints: tuple[Endpoint, ...] = tuple(endpoints)
        self._metadata = (("authorization", f"Bearer {token}"),) if token is not None else ()
        self._channel, self._tls = open_channel(
            endpoints,
            ca_file=ca_file,
            client_cert_file=client_cert_file,
            client_key_file=client_key_file,
        )
        self._stub = rpc.FieldServiceStub(self._channel)
        self._games = rpc.GameServiceStub(self._channel)
        self._health = health_pb2_grpc.HealthStub(self._channel)

    def compute_fields(self, world: World, *, timeout: float | None = DEFAULT, **fields: bool) -> Fields:
        """`ComputeFields`: P_S^k and area coverage, and the fields asked for
        by name, `gain=True` unless told otherwise (`p_r=True`,
        `observation=True`, `ctarget=True`: the proto's fields, see
        `Fields`)."""
        known = field_names()
        asked = {"gain": True, **fields}
        for name, on in asked.items():
            if name not in known:
                raise ValueError(f"{name}: not a field (one of {', '.join(known)})")
            if not isinstance(on, bool):
                raise TypeError(f"{name}: expected True or False, got {on!r}")
        request = pb.ComputeFieldsRequest(
            snapshot=_snapshot(world),
            # Raw bytes, read without a loop (NumPy's frombuffer); a server
            # that predates the option ignores it and answers in `values`,
            # which reads too.
            encoding=pb.FIELD_ENCODING_LITTLE_ENDIAN,
            **asked,
        )
        return Fields.from_proto(self._call(self._stub.ComputeFields, request, timeout))

    def plan_path(
        self,
        world: World,
        sensor: int,
        goal: Sequence[float],
        *,
        cost: str = "reward",
        nearest_free_goal: bool = False,
        timeout: float | None = DEFAULT,
    ) -> PathPlan:
        """`PlanPath`: sensor `sensor`'s A* path to `goal` (x, y) m, priced by
        its reward field (`cost="reward"`) or by length alone (`"length"`).
        With `nearest_free_goal`, a goal off the sensor's free cells moves
        to the nearest free cell instead of being refused."""
        if cost not in _PATH_COSTS:
            raise ValueError(f"cost: expected 'reward' or 'length', got {cost!r}")
        request = pb.PlanPathRequest(
            snapshot=_snapshot(world),
            sensor=sensor,
            goal=point(goal, "goal"),
            cost=_PATH_COSTS[cost],
            nearest_free_goal=nearest_free_goal,
        )
        return PathPlan.from_proto(self._call(self._stub.PlanPath, request, timeout))

    def deploy(
        self,
        world: World,
        target: int,
        *,
        busy: Iterable[int] = (),
        timeout: float | None = DEFAULT,
    ) -> Deployment:
        """`Deploy`: the task the track of `target` needs and who takes it;
        sensors in `busy` (ids) are no candidates."""
        request = pb.DeployRequest(snapshot=_snapshot(world), target=target, busy=list(busy))
        return Deployment.from_proto(self._call(self._stub.Deploy, request, timeout))

    def associate(
        self,
        tracks: Iterable[Track],
        detections: Iterable[Detection],
        *,
        gate: Mapping[str, float] | None = None,
        timeout: float | None = DEFAULT,
    ) -> Association:
        """`Associate`: files `detections` (their order kept) into `tracks`
        by the game's gated-nearest rule; `gate` holds `AssociationGate`
        fields (unset ones take the scenario file's defaults)."""
        request = pb.AssociateRequest(
            tracks=[track_message(t, f"tracks[{i}]") for i, t in enumerate(tracks)],
            detections=[detection_message(d, f"detections[{i}]") for i, d in enumerate(detections)],
        )
        if gate is not None:
            try:
                request.gate.CopyFrom(pb.AssociationGate(**gate))
            except (ValueError, TypeError) as e:
                raise type(e)(f"gate: {e}") from None
        return Association.from_proto(self._call(self._stub.Associate, request, timeout))

    def create_game(
        self,
        scenario: str | PathLike[str] | None = None,
        *,
        scenario_toml: str | None = None,
        snapshot: World | None = None,
        settings_toml: str = "",
        settings: Mapping[str, Mapping[str, Any]] | pb.GameSettings | None = None,
        seed: int | None = None,
        controlled: Iterable[int] = (),
        decision_interval: float | None = None,
        window: int | None = None,
        reward: Mapping[str, float | bool] | None = None,
        full_control: bool = False,
        timeout: float | None = DEFAULT,
    ) -> Game:
        """`CreateGame`: a game held by the server, from a scenario file
        (`scenario`, a path, or its text as `scenario_toml`) or a `World`
        (`snapshot`) with the file's game sections as `settings` (a dict of
        tables as the file writes them, `{"game": {"duration": 300},
        "targets": {"speed": [0.5, 1.0]}}`, or a `GameSettings` message) or
        as their TOML text `settings_toml`.

        `seed` unset is the scenario's `[game] seed`; `controlled` the sensor
        ids this client steps (the others are AUTO); `decision_interval` the
        seconds one step plays (a whole multiple of dt; unset: dt); `window`
        the side W of each observation window (unset: 11); `reward` holds
        `RewardOptions` fields (`detection`, `kth`, `capture`, `w_d`,
        `team_reward`). A game lives on one server: this client must have
        been given one address."""
        if len(self._endpoints) != 1:
            raise ValueError("address: a game is held by one server; make the client with one address")
        controlled = list(controlled)
        for i, j in enumerate(controlled):
            _check_integer(j, f"controlled[{i}]", 2**32)
        if seed is not None:
            _check_integer(seed, "seed", 2**64)
        if window is not None:
            _check_integer(window, "window", 2**32)
        if decision_interval is not None and (
            isinstance(decision_interval, bool) or not isinstance(decision_interval, (int, float))
        ):
            raise ValueError(f"decision_interval: expected a number of seconds, got {decision_interval!r}")
        if not isinstance(full_control, bool):
            raise ValueError(f"full_control: expected True or False, got {full_control!r}")
        sources = [scenario is not None, scenario_toml is not None, snapshot is not None]
        if sum(sources) != 1:
            raise ValueError("scenario, scenario_toml, snapshot: give exactly one")
        if scenario is not None:
            scenario_toml = Path(scenario).read_text()
        if (settings is not None or settings_toml) and snapshot is None:
            raise ValueError("settings, settings_toml: only with snapshot (a scenario file has its own)")
        if settings is not None and settings_toml:
            raise ValueError("settings, settings_toml: give one or the other")
        if snapshot is not None:
            game = pb.SnapshotGame(world=_snapshot(snapshot), settings_toml=settings_toml)
            if settings is not None:
                game.settings.CopyFrom(game_settings(settings))
            source = pb.GameScenario(snapshot=game)
        else:
            source = pb.GameScenario(scenario_toml=scenario_toml)
        request = pb.CreateGameRequest(
            scenario=source,
            seed=seed,
            controlled=controlled,
            decision_interval=decision_interval,
            observation=pb.ObservationOptions(window=window, encoding=pb.FIELD_ENCODING_LITTLE_ENDIAN),
            full_control=full_control,
        )
        if reward is not None:
            try:
                request.reward.CopyFrom(pb.RewardOptions(**reward))
            except (ValueError, TypeError) as e:
                raise type(e)(f"reward: {e}") from None
        reply = self._once(self._games.CreateGame, request, timeout)
        return Game(self._games, self._once, reply)

    def health(self, service: str = "", *, timeout: float | None = DEFAULT) -> str:
        """gRPC health of `service` ("" for the server): "SERVING",
        "NOT_SERVING", ..."""
        reply = self._call(self._health.Check, health_pb2.HealthCheckRequest(service=service), timeout)
        return health_pb2.HealthCheckResponse.ServingStatus.Name(reply.status)

    def close(self) -> None:
        """Closes the channel; calls in flight are cancelled."""
        self._channel.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        addresses = [e.hostport for e in self._endpoints]
        shown = addresses[0] if len(addresses) == 1 else addresses
        # The token itself never appears: only whether there is one.
        token = ", token=<set>" if self._metadata else ""
        where = ", local=True" if self.local is not None else ""
        return f"Client({shown!r}{where}, tls={self._tls}{token}, timeout={self._timeout})"

    def _failure(self, e: grpc.RpcError) -> ServiceError:
        """The exception of a failed call: `NoServerError` when nothing
        answers at the address (refused, unresolved, or a deadline passed
        with no connection), else the status as `ServiceError`."""
        error = ServiceError.from_rpc_error(e)
        never = error.code == grpc.StatusCode.UNAVAILABLE and _NEVER_CONNECTED.search(error.message)
        timed_out = error.code == grpc.StatusCode.DEADLINE_EXCEEDED and not self._connects()
        if never or timed_out:
            addresses = ", ".join(e.hostport for e in self._endpoints)
            return NoServerError(addresses, error.code, error.message)
        return error

    def _connects(self, within_s: float = _READY_PROBE_S) -> bool:
        """Whether the channel is connected, or connects within `within_s`:
        asked only after a deadline passed, to tell a slow server (connected)
        from none (a connection that never came). A probe, not a watch kept
        for the client's life: a channel subscription's thread would outlive
        an unclosed client and hold up the interpreter's exit."""
        ready = grpc.channel_ready_future(self._channel)
        try:
            ready.result(timeout=within_s)
            return True
        except grpc.FutureTimeoutError:
            return False
        finally:
            ready.cancel()

    def _once(self, method: Callable[..., Reply], request: Any, timeout: float | None) -> Reply:
        """A call sent once: a game's calls change the game, so one cut
        off is not sent again (a second Step would play a second interval)."""
        deadline = self._timeout if timeout is DEFAULT else _checked_timeout(timeout, "timeout")
        try:
            return method(request, timeout=deadline, metadata=self._metadata)
        except grpc.RpcError as e:
            raise self._failure(e) from e

    def _call(self, method: Callable[..., Reply], request: Any, timeout: float | None) -> Reply:
        deadline = self._timeout if timeout is DEFAULT else _checked_timeout(timeout, "timeout")
        started = time.monotonic()
        backoff = _FIRST_BACKOFF_S
        for attempt in range(1, _ATTEMPTS + 1):
            left = None if deadline is None else deadline - (time.monotonic() - started)
            try:
                return method(request, timeout=left, metadata=self._metadata)
            except grpc.RpcError as e:
                error = self._failure(e)
                past = deadline is not None and time.monotonic() - started >= deadline
                # gRPC's own retry policy covers a call that never reached a
                # server; one cut off after its reply began (a server killed
                # while sending) surfaces as UNAVAILABLE, and every RPC is
                # stateless, so it is sent again (to the next server of a list).
                if error.code == grpc.StatusCode.UNAVAILABLE and attempt < _ATTEMPTS and not past:
                    time.sleep(backoff if left is None else min(backoff, max(left, 0.0)))
                    backoff = min(backoff * _MULTIPLIER, _MAX_BACKOFF_S)
                    continue
                # The server keeps the deadline too (grpc-timeout) and answers
                # its passing with CANCELLED, which can arrive before grpcio's
                # own timer fires: past the deadline, that is DEADLINE_EXCEEDED
                # whichever side noticed first.
                if error.code == grpc.StatusCode.CANCELLED and past:
                    error = ServiceError(grpc.StatusCode.DEADLINE_EXCEEDED, error.message)
                raise error from e
        raise AssertionError("unreachable: the last attempt returns or raises")


def _snapshot(world: World) -> pb.WorldSnapshot:
    if not isinstance(world, World):
        raise TypeError(f"world: expected a marcopolo.World, got {type(world).__name__}")
    return world._snapshot


def _check_integer(value: Any, name: str, end: int) -> None:
    """`value` is a whole number in 0 .. end - 1 (what its proto field holds)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}: expected a whole number, got {value!r}")
    if not 0 <= int(value) < end:
        raise ValueError(f"{name}: {int(value)} is not in 0 to {end - 1}")


def _checked_timeout(value: float | None, name: str) -> float | None:
    if value is None:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ValueError(f"{name}: must be a positive number of seconds or None, got {value!r}")
    return float(value)
