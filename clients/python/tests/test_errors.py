"""Errors: what the server refuses comes back as ServiceError with the
gRPC code and the field its status details name; a call past its deadline
is DEADLINE_EXCEEDED; an address where nothing answers is NoServerError,
saying what to do; bad Python arguments are refused before anything is
sent, naming the argument; a missing or failing binary says so."""

from __future__ import annotations

import math
import pickle
import socket
import time

import grpc
import pytest

import marcopolo
from marcopolo import Client, Sensor, World

from worlds import AREA, SENSORS, small_world


def refused(call) -> marcopolo.ServiceError:
    with pytest.raises(marcopolo.ServiceError) as caught:
        call()
    return caught.value


def test_an_invalid_snapshot_is_refused_naming_the_field(client):
    sensors = list(SENSORS)
    sensors[1] = Sensor("ugv", (80.0, 20.0), radius=-1.0, speed=2.5)
    e = refused(lambda: client.compute_fields(small_world(sensors=sensors)))
    assert e.code == grpc.StatusCode.INVALID_ARGUMENT
    assert e.field == "sensors[1].radius"
    assert e.description == "must be greater than 0, got -1"
    assert e.message == "sensors[1].radius: must be greater than 0, got -1"
    assert str(e) == "INVALID_ARGUMENT: sensors[1].radius: must be greater than 0, got -1"
    again = pickle.loads(pickle.dumps(e))
    assert (again.code, again.message, again.field, again.description) == (
        e.code,
        e.message,
        e.field,
        e.description,
    )

    area = list(AREA)
    area[1] = (math.inf, 0.0)
    e = refused(lambda: client.compute_fields(World(area, 2.0, SENSORS)))
    assert (e.code, e.field) == (grpc.StatusCode.INVALID_ARGUMENT, "area.vertices[1].x")

    e = refused(lambda: client.compute_fields(small_world(time=5.0)))
    assert (e.code, e.field) == (grpc.StatusCode.INVALID_ARGUMENT, "time")


def test_request_fields_are_named_too(client):
    world = small_world()
    e = refused(lambda: client.plan_path(world, 99, (30.0, 40.0)))
    assert e.field == "sensor" and "the valid ids are 0 to 2" in e.message
    # (51, 21) is inside the obstacle: not a free cell for a UGV.
    e = refused(lambda: client.plan_path(world, 0, (51.0, 21.0)))
    assert e.field == "goal" and "nearest free cell" in e.message
    assert client.plan_path(world, 0, (51.0, 21.0), nearest_free_goal=True).found
    e = refused(lambda: client.deploy(world, 42))
    assert (e.code, e.field) == (grpc.StatusCode.INVALID_ARGUMENT, "target")


def test_a_grid_over_the_cap_is_resource_exhausted_naming_the_cell(client):
    e = refused(lambda: client.compute_fields(World(AREA, 0.01, SENSORS)))
    assert e.code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert e.field == "grid.cell" and "over the limit of 1048576 cells" in e.description


def slow_world() -> World:
    # A 1000 x 1000 grid, 16 sensors, the default line space: seconds of
    # work for the server, far beyond the deadlines below.
    sensors = [Sensor("uav", (100.0 + 50.0 * i, 500.0), radius=30.0, speed=6.0) for i in range(16)]
    return World([(0.0, 0.0), (1000.0, 0.0), (1000.0, 1000.0), (0.0, 1000.0)], 1.0, sensors)


def test_a_call_past_its_deadline_is_deadline_exceeded(server):
    with Client(server.address, timeout=0.2) as c:
        started = time.monotonic()
        e = refused(lambda: c.compute_fields(slow_world()))
        assert e.code == grpc.StatusCode.DEADLINE_EXCEEDED
        assert time.monotonic() - started < 5.0
        # The per-call deadline overrides the default, both ways.
        assert c.compute_fields(small_world(), timeout=60).nx == 50
    with Client(server.address, timeout=60) as c:
        e = refused(lambda: c.compute_fields(slow_world(), timeout=0.2))
        assert e.code == grpc.StatusCode.DEADLINE_EXCEEDED


NO_SERVER = 'no marcopolo server at {} — start `marcopolo serve`, or use server="local"'


def test_a_server_that_is_not_there_is_no_server_after_bounded_retries():
    # Port 1 on loopback: nothing listens, every try is refused at once.
    with Client("127.0.0.1:1", timeout=30) as c:
        started = time.monotonic()
        e = refused(lambda: c.compute_fields(small_world()))
        assert isinstance(e, marcopolo.NoServerError)
        assert str(e) == NO_SERVER.format("127.0.0.1:1")
        assert e.code == grpc.StatusCode.UNAVAILABLE and e.address == "127.0.0.1:1"
        assert "Connection refused" in e.reason
        assert time.monotonic() - started < 20.0
        again = pickle.loads(pickle.dumps(e))
        assert (str(again), again.code, again.reason) == (str(e), e.code, e.reason)
    # Every address of a list; a game's call (sent once) says the same.
    with Client(["127.0.0.1:1", "127.0.0.1:2"], timeout=30) as c:
        assert str(refused(c.health)) == NO_SERVER.format("127.0.0.1:1, 127.0.0.1:2")
    with Client("127.0.0.1:1", timeout=30) as c:
        assert str(refused(lambda: c.create_game(scenario_toml="x"))) == NO_SERVER.format("127.0.0.1:1")
    with Client("no-such-host.invalid:50051", timeout=30) as c:
        assert str(refused(c.health)) == NO_SERVER.format("no-such-host.invalid:50051")


def test_a_port_that_never_answers_is_no_server_at_the_deadline():
    # The kernel takes the connection (backlog) and nothing ever speaks
    # HTTP/2: the channel never gets ready, and the deadline passes.
    with socket.socket() as mute:
        mute.bind(("127.0.0.1", 0))
        mute.listen(8)
        address = f"127.0.0.1:{mute.getsockname()[1]}"
        with Client(address, timeout=1.0) as c:
            e = refused(c.health)
    assert isinstance(e, marcopolo.NoServerError) and e.code == grpc.StatusCode.DEADLINE_EXCEEDED
    assert str(e) == NO_SERVER.format(address)


def test_a_server_that_is_there_but_slow_is_still_deadline_exceeded(server):
    with Client(server.address, timeout=0.2) as c:
        c.health(timeout=60)  # connected
        e = refused(lambda: c.compute_fields(slow_world()))
    assert type(e) is marcopolo.ServiceError and e.code == grpc.StatusCode.DEADLINE_EXCEEDED


def test_python_arguments_are_checked_naming_them():
    with pytest.raises(ValueError, match=r"^area\.vertices\[1\]: expected a point \(x, y\), got 3 numbers$"):
        World([(0, 0), (1, 0, 2), (1, 1)], 1.0, SENSORS)
    with pytest.raises(TypeError, match=r"^sensors\[0\]\.radius: expected a number, got 'ten'$"):
        World(AREA, 1.0, [Sensor("ugv", (1, 1), radius="ten", speed=1.0)])
    with pytest.raises(ValueError, match=r"^sensors\[0\]\.kind: unknown value 'boat' \(one of ugv, uav\)$"):
        World(AREA, 1.0, [Sensor("boat", (1, 1), radius=1.0, speed=1.0)])
    with pytest.raises(ValueError, match=r"^sensors\[0\]\.mode: unknown value 'resting'"):
        World(AREA, 1.0, [Sensor("ugv", (1, 1), radius=1.0, speed=1.0, mode="resting")])
    with pytest.raises(ValueError, match=r"^coverage: .*kk"):
        World(AREA, 1.0, SENSORS, coverage={"kk": 2})
    with pytest.raises(TypeError, match=r"^tracks\[0\]: expected a marcopolo.Track"):
        World(AREA, 1.0, SENSORS, tracks=[(1, [])])
    with pytest.raises(ValueError, match=r"^address: expected HOST:PORT"):
        Client("localhost")
    with pytest.raises(ValueError, match=r"^address\[1\]: expected HOST:PORT"):
        Client(["127.0.0.1:5000", "127.0.0.1"])
    with pytest.raises(ValueError, match=r"^timeout: must be a positive number of seconds"):
        Client("127.0.0.1:5000", timeout=0)
    with pytest.raises(ValueError, match=r"^client_cert_file, client_key_file: give both"):
        Client("127.0.0.1:5000", client_cert_file="cert.pem")
    with pytest.raises(ValueError, match=r"^address: http:// asks for plaintext"):
        Client("http://127.0.0.1:5000", ca_file="ca.pem")
    with pytest.raises(ValueError, match=r"^address, server: give one or the other"):
        Client("127.0.0.1:5000", server="127.0.0.1:5001")
    with pytest.raises(ValueError, match=r"^ca_file, client_cert_file, client_key_file: the local server is"):
        Client(server="local", ca_file="ca.pem")
    with Client("127.0.0.1:5000") as c:
        with pytest.raises(ValueError, match=r"^cost: expected 'reward' or 'length', got 'fast'$"):
            c.plan_path(small_world(), 0, (1, 1), cost="fast")
        with pytest.raises(ValueError, match=r"^timeout: must be a positive number"):
            c.compute_fields(small_world(), timeout=math.nan)


def test_the_token_never_shows(server):
    secret = "not-for-your-eyes-4711"
    with Client(server.address, token=secret, timeout=60) as c:
        assert secret not in repr(c) and "token=<set>" in repr(c)
        # A server without tokens ignores the header.
        assert c.health() == "SERVING"


def test_from_scenario_says_why_it_failed(tmp_path, monkeypatch):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        "[area]\npolygon = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]\n[grid]\ncell = 1.0\n"
        '[[sensors]]\nkind = "ugv"\nposition = [2.0, 1.0]\nradius = -1.0\nspeed = 1.0\n'
    )
    with pytest.raises(
        marcopolo.BinaryError, match=r"exit status 2: .*sensors\[0\]\.radius: must be greater than 0"
    ):
        World.from_scenario(bad)
    with pytest.raises(
        marcopolo.BinaryError, match=r"exit status 2: .*cannot read the file: No such file or directory"
    ):
        World.from_scenario(tmp_path / "missing.toml")
    monkeypatch.setenv("MARCOPOLO_BIN", str(tmp_path / "no-binary"))
    with pytest.raises(marcopolo.BinaryError, match=r"^MARCOPOLO_BIN=.*no-binary is not an executable file$"):
        World.from_scenario(bad)
    monkeypatch.delenv("MARCOPOLO_BIN")
    monkeypatch.setenv("PATH", str(tmp_path))
    # Whether or not this install carries a binary: here it does not.
    monkeypatch.setattr(marcopolo.binary, "BUNDLED", tmp_path / "_bin" / "marcopolo")
    with pytest.raises(marcopolo.BinaryError) as missing:
        World.from_scenario(bad)
    text = str(missing.value)
    assert text.startswith("no marcopolo binary: this install carries none (")
    assert "MARCOPOLO_BIN is not set and it is not on PATH" in text
    for advice in ("pip install marcopolo-tracking", "cargo install --locked --path .", "set MARCOPOLO_BIN"):
        assert advice in text, text
    with pytest.raises(marcopolo.BinaryError, match="^no marcopolo binary"):
        marcopolo.local_server()


def test_a_file_that_is_no_snapshot_is_refused(tmp_path):
    junk = tmp_path / "junk.binpb"
    junk.write_bytes(b"\xff\xff\xff")
    with pytest.raises(ValueError, match=r"junk\.binpb: not a binary marcopolo\.v1\.WorldSnapshot"):
        World.from_snapshot(junk)
