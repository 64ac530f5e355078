"""Fixtures of the marcopolo package's tests: real `marcopolo serve`
processes on loopback (port 0), started from the binary `find_binary`
finds (`$MARCOPOLO_BIN`, which tests/python_client.rs sets to its build;
else the bundled one or `marcopolo` on PATH) and stopped (SIGTERM, then
wait) whatever the test did, and a fixture that starts more of them for
one test."""

from __future__ import annotations

import hashlib
import os
import re
import signal
import subprocess
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

import marcopolo

SOURCE = Path(__file__).resolve().parents[1] / "src" / "marcopolo"
LAUNCHER = SOURCE.parent / "_marcopolo_launcher.py"
PROTO = Path(__file__).resolve().parents[3] / "proto" / "marcopolo" / "v1" / "marcopolo.proto"


def pytest_configure(config: pytest.Config) -> None:
    """Refuses to test an installed package that is not this checkout's:
    its modules differ from src/, or its stubs come from another proto."""
    installed = Path(marcopolo.__file__).resolve().parent
    # The package's modules, and the `marcopolo` command's launcher beside it.
    pairs = [(p, installed / p.relative_to(SOURCE)) for p in sorted(SOURCE.rglob("*.py"))]
    pairs.append((LAUNCHER, installed.parent / LAUNCHER.name))
    stale = [
        str(source.relative_to(SOURCE.parent))
        for source, copy in pairs
        if "_pb2" not in source.name
        and source.name not in ("_proto_source.py", "_build.py")
        and (not copy.is_file() or copy.read_bytes() != source.read_bytes())
    ]
    from marcopolo.v1._proto_source import PROTO_SHA256

    if hashlib.sha256(PROTO.read_bytes()).hexdigest() != PROTO_SHA256:
        stale.append(f"the stubs (made from another {PROTO.name})")
    if stale:
        raise pytest.UsageError(
            f"the installed marcopolo ({installed}) is not this checkout's: {', '.join(stale)} "
            "differ; reinstall it: python3 -m pip install './clients/python[test]'"
        )


def binary() -> Path:
    """The marcopolo binary; a failure (not a skip) when there is none."""
    try:
        return marcopolo.find_binary()
    except marcopolo.BinaryError as e:
        pytest.fail(f"these tests need the marcopolo binary: {e}")


class Server:
    """One `marcopolo serve` process and the addresses it printed."""

    def __init__(self, *args: str, metrics: bool = False, startup_s: float = 60.0) -> None:
        command = [str(binary()), "serve", "--addr", "127.0.0.1:0", *args]
        if metrics:
            command += ["--metrics-addr", "127.0.0.1:0"]
        # stderr goes to a file, not a pipe: the server logs a line per
        # request, and a pipe nobody drains would block it.
        self.log = tempfile.NamedTemporaryFile(prefix="marcopolo-serve-", suffix=".log", delete=False)
        self.process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=self.log)
        self.address = ""
        self.metrics_address = ""
        try:
            self._wait_for_addresses(metrics, startup_s)
        except BaseException:
            self.stop()
            raise

    def _wait_for_addresses(self, metrics: bool, startup_s: float) -> None:
        end = time.monotonic() + startup_s
        while time.monotonic() < end:
            text = self.stderr()
            listening = re.search(r"listening on (\S+)", text)
            metrics_on = re.search(r"metrics on (\S+)", text)
            if listening and (metrics_on or not metrics):
                self.address = listening.group(1)
                self.metrics_address = metrics_on.group(1) if metrics_on else ""
                return
            if self.process.poll() is not None:
                raise RuntimeError(f"marcopolo serve exited with {self.process.returncode}: {text}")
            time.sleep(0.02)
        raise RuntimeError(f"marcopolo serve printed no address in {startup_s} s: {self.stderr()}")

    def stderr(self) -> str:
        return Path(self.log.name).read_text(errors="replace")

    def metric(self, name: str, **labels: str) -> float:
        """The sample `name` with these labels from the server's metrics,
        read by prometheus_client's parser; 0 when there is none."""
        from prometheus_client.parser import text_string_to_metric_families

        with urllib.request.urlopen(f"http://{self.metrics_address}/metrics", timeout=10) as reply:
            text = reply.read().decode()
        for family in text_string_to_metric_families(text):
            for sample in family.samples:
                if sample.name == name and all(sample.labels.get(k) == v for k, v in labels.items()):
                    return sample.value
        return 0.0

    def requests_ok(self, method: str) -> float:
        """`marcopolo_requests_total{method, code="OK"}`."""
        return self.metric("marcopolo_requests_total", method=method, code="OK")

    def stop(self) -> None:
        """SIGTERM, then wait for it to exit (killed after 30 s); again is a no-op."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if not self.log.closed:
            self.log.close()
            os.unlink(self.log.name)


@pytest.fixture(scope="session")
def server() -> Iterator[Server]:
    """One server for the whole session."""
    s = Server()
    try:
        yield s
    finally:
        s.stop()


@pytest.fixture
def client(server: Server) -> Iterator[marcopolo.Client]:
    with marcopolo.Client(server.address, timeout=120) as c:
        yield c


@pytest.fixture
def start_server() -> Iterator:
    """Starts servers for one test (`start_server(*args, metrics=...)`) and
    stops every one of them after it."""
    started: list[Server] = []

    def start(*args: str, metrics: bool = False) -> Server:
        s = Server(*args, metrics=metrics)
        started.append(s)
        return s

    try:
        yield start
    finally:
        for s in started:
            s.stop()
