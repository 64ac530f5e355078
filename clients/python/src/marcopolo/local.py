"""`local_server()`: a `marcopolo serve` of this process's own, on loopback.

It runs the binary `find_binary` finds (`$MARCOPOLO_BIN`, the one the wheel
carries, or `marcopolo` on PATH) as `marcopolo serve --addr 127.0.0.1:0`:
the server binds a free port itself and prints `listening on ADDR`, which
is read here (no port is guessed, so two processes never race for one);
then its gRPC health check must answer SERVING. It is stopped (SIGTERM,
then SIGKILL after `stop_s`) by `close()`, at the end of a `with` block, or
when the interpreter exits, whichever comes first; and it stops itself when
its stdin, a pipe from this process, closes: when this process and every
fork of it have exited, even by `os._exit` or SIGKILL.

`Client()` and the environments' `server="local"` share one such server
per process (`shared()`), started on first use and stopped at exit.

The server runs in a session of its own: a Ctrl-C in the terminal stops
the Python code, not the server under it (it is stopped at exit). Its
stderr (a line per request) is kept, the last `LOG_LINES` lines, for
`log()` and for the error when it does not start."""

from __future__ import annotations

import collections
import os
import re
import signal
import subprocess
import threading
import time
import weakref
from collections.abc import Sequence

import grpc
from grpc_health.v1 import health_pb2, health_pb2_grpc

from .binary import find_binary
from .errors import BinaryError

#: The stderr lines a server keeps for `log()`.
LOG_LINES = 200

_LISTENING = re.compile(r"^listening on (\S+)$")


class LocalServer:
    """A `marcopolo serve` on 127.0.0.1 that this process started.

    Attributes:
        address: "127.0.0.1:PORT", what `Client(address)` takes.
        process: the `subprocess.Popen` of the server.
    """

    def __init__(self, *args: str, startup_s: float = 60.0, stop_s: float = 10.0) -> None:
        if any(a == "--addr" or a.startswith("--addr=") for a in args):
            raise ValueError("args: a local server listens on 127.0.0.1 with a free port; leave out --addr")
        binary = find_binary()
        command = [str(binary), "serve", "--addr", "127.0.0.1:0", "--stop-when-stdin-closes", *args]
        try:
            # Its stdin is a pipe only this process (and its forks) hold: the
            # server stops when the last of them exits, however it exits
            # (a worker ended by os._exit or SIGKILL runs no finalizer).
            self.process = subprocess.Popen(
                command,
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                start_new_session=True,
            )
        except OSError as e:
            raise BinaryError(f"`{' '.join(command)}` could not start: {e}") from e
        self._command = " ".join(command)
        self._lines: collections.deque[str] = collections.deque(maxlen=LOG_LINES)
        self._address_seen = threading.Event()
        self.address = ""
        # Stops the server when this object goes or the interpreter exits.
        self._finalizer = weakref.finalize(self, _stop, self.process, stop_s, os.getpid())
        threading.Thread(target=self._drain, name="marcopolo-local-server-log", daemon=True).start()
        try:
            self._wait_until_serving(startup_s)
        except BaseException:
            self.close()
            raise

    def _drain(self) -> None:
        """Reads the server's stderr to its end (it never blocks on a full
        pipe), keeping the last lines; the first `listening on` is the address."""
        assert self.process.stderr is not None
        for raw in self.process.stderr:
            line = raw.decode(errors="replace").rstrip("\n")
            self._lines.append(line)
            if not self._address_seen.is_set():
                found = _LISTENING.match(line)
                if found:
                    self.address = found.group(1)
                    self._address_seen.set()
        self._address_seen.set()

    def _wait_until_serving(self, startup_s: float) -> None:
        end = time.monotonic() + startup_s
        if not self._address_seen.wait(startup_s) or not self.address:
            status = self.process.poll()
            if status is not None:
                raise BinaryError(
                    f"`{self._command}` exited with status {status} before listening: {self.log().strip()}"
                )
            raise BinaryError(f"`{self._command}` printed no address in {startup_s} s: {self.log().strip()}")
        with grpc.insecure_channel(self.address) as channel:
            health = health_pb2_grpc.HealthStub(channel)
            while True:
                left = end - time.monotonic()
                try:
                    reply = health.Check(
                        health_pb2.HealthCheckRequest(), timeout=max(left, 0.1), wait_for_ready=True
                    )
                    if reply.status == health_pb2.HealthCheckResponse.SERVING:
                        return
                except grpc.RpcError as e:
                    if self.process.poll() is not None or left <= 0:
                        raise BinaryError(
                            f"`{self._command}` listens on {self.address} but its health check "
                            f"failed ({e.code().name}): {self.log().strip()}"
                        ) from None
                if left <= 0:
                    raise BinaryError(f"`{self._command}` was not SERVING after {startup_s} s")
                time.sleep(0.05)

    def log(self) -> str:
        """The server's last `LOG_LINES` lines of stderr."""
        return "\n".join(self._lines)

    @property
    def running(self) -> bool:
        """Whether the server process is still there."""
        return self.process.poll() is None

    def close(self) -> None:
        """Stops the server (SIGTERM; SIGKILL if it has not exited after
        `stop_s`); again is a no-op."""
        self._finalizer()

    def __enter__(self) -> LocalServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "running" if self.running else f"exited with {self.process.returncode}"
        return f"LocalServer({self.address!r}, pid={self.process.pid}, {state})"


def _stop(process: subprocess.Popen[bytes], stop_s: float, owner: int) -> None:
    """SIGTERM, wait, SIGKILL: a server only the process that started it
    stops (a forked child inherits the object, not the server)."""
    if os.getpid() != owner or process.poll() is not None:
        return
    process.send_signal(signal.SIGTERM)
    try:
        process.wait(timeout=stop_s)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    if process.stdin is not None:
        process.stdin.close()


def local_server(*args: str, startup_s: float = 60.0, stop_s: float = 10.0) -> LocalServer:
    """Starts `marcopolo serve --addr 127.0.0.1:0 ARGS...` and returns it
    once it answers its health check; use it as a context manager or call
    `close()` (else it stops when the interpreter exits).

        with marcopolo.local_server() as server, marcopolo.Client(server.address) as client:
            fields = client.compute_fields(world)

    `args` are more `serve` flags (`"--backend", "gpu"`; not `--addr`).

    Raises:
        BinaryError: no binary (the message says where it looked), or the
            server exited or did not answer within `startup_s` (its stderr
            is in the message).
    """
    return LocalServer(*args, startup_s=startup_s, stop_s=stop_s)


_shared: LocalServer | None = None
_shared_lock = threading.Lock()


def _forget_after_fork() -> None:
    """In a forked child: the parent's server stays the parent's (the child
    starts its own on first use), and the lock starts free (a fork taken
    while another thread held it would hold it forever)."""
    global _shared, _shared_lock
    _shared = None
    _shared_lock = threading.Lock()


os.register_at_fork(after_in_child=_forget_after_fork)


def shared(args: Sequence[str] = ()) -> LocalServer:
    """The process's shared local server, started on first use (and again
    if it has exited); what `Client()` and `server="local"` use. `args` are
    read only when it starts."""
    global _shared
    with _shared_lock:
        if _shared is None or not _shared.running or _shared._finalizer.peek() is None:
            _shared = LocalServer(*args)
        return _shared
