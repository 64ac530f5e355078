"""`marcopolo.local_server()` and `Client()`: a server of the process's
own on loopback, from the binary `find_binary` finds, answering its health
check when handed over and gone after `close()`, a `with` block or the
interpreter's exit; `Client()` / `Client("local")` / `Client(server="local")`
share one."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

import pytest
from conftest import binary

import marcopolo
from marcopolo import Client

from worlds import small_world


def gone(pid: int, within_s: float = 15.0) -> bool:
    """Whether process `pid` has exited (and been reaped) within `within_s`."""
    end = time.monotonic() + within_s
    while time.monotonic() < end:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        # A zombie is gone for our purposes.
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().split()[2] == "Z":
                    return True
        except FileNotFoundError:
            return True
        time.sleep(0.05)
    return False


def test_a_local_server_serves_until_closed():
    with marcopolo.local_server() as server:
        host, port = server.address.rsplit(":", 1)
        assert host == "127.0.0.1" and 0 < int(port) < 65536
        assert server.running and repr(server).endswith(", running)")
        with Client(server.address, timeout=60) as client:
            assert client.health() == "SERVING"
            assert client.compute_fields(small_world()).nx == 50
        # Its log holds the request lines, not only the start.
        assert f"listening on {server.address}" in server.log()
        assert "ComputeFields" in server.log()
        pid = server.process.pid
    assert not server.running and gone(pid)
    server.close()  # again: nothing
    with Client(server.address, timeout=10) as client:
        with pytest.raises(marcopolo.NoServerError):
            client.health()


def test_two_local_servers_have_two_ports_and_take_serve_flags():
    with (
        marcopolo.local_server("--max-sensors", "2") as a,
        marcopolo.local_server() as b,
        Client(a.address, timeout=60) as ca,
        Client(b.address, timeout=60) as cb,
    ):
        assert a.address != b.address
        # Three sensors: over a's cap, within b's.
        with pytest.raises(marcopolo.ServiceError) as refused:
            ca.compute_fields(small_world())
        assert refused.value.code.name == "RESOURCE_EXHAUSTED"
        assert cb.compute_fields(small_world()).nx == 50


def test_a_local_server_that_cannot_start_says_why():
    with pytest.raises(ValueError, match="leave out --addr"):
        marcopolo.local_server("--addr", "127.0.0.1:5000")
    with pytest.raises(marcopolo.BinaryError, match=r"exited with status 2 before listening: .*--max-games"):
        marcopolo.local_server("--max-games", "0")


def test_client_without_an_address_shares_the_process_local_server():
    with Client(timeout=60) as first, Client("local") as second, Client(server="local") as third:
        assert first.local is not None and first.local is second.local is third.local
        assert repr(first).startswith(f"Client({first.local.address!r}, local=True")
        assert first.compute_fields(small_world()).nx == 50
        assert third.health() == "SERVING"
    # Closing its clients leaves it serving for the next.
    assert first.local.running
    with Client() as again:
        assert again.local is first.local


def test_the_local_server_stops_when_the_interpreter_exits(tmp_path):
    script = textwrap.dedent(
        """
        import marcopolo
        client = marcopolo.Client(timeout=60)
        assert client.health() == "SERVING"
        print(client.local.process.pid, flush=True)
        # No close(): the interpreter's exit stops it.
        """
    )
    env = dict(os.environ, MARCOPOLO_BIN=str(binary()))
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    pid = int(done.stdout.strip())
    assert gone(pid), f"the local server {pid} outlived its interpreter"
