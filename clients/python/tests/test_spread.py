"""Several servers in one Client: calls spread round robin (counted by
each server's own metrics, read with prometheus_client's parser), and a
server that goes away costs retries, not calls: stopped between calls
(SIGTERM) or killed in the middle of a concurrent batch (SIGKILL)."""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

from marcopolo import Client

from worlds import small_world


def test_calls_spread_over_both_servers_and_survive_one_stopping(start_server):
    a, b = start_server(metrics=True), start_server(metrics=True)
    world = small_world()
    # One by name: a list resolves host names itself.
    with Client([a.address, b.address.replace("127.0.0.1", "localhost")], timeout=60) as c:
        # Until both are connected, calls go to whichever is: warm up
        # until each has answered one (round robin reaches b soon or never).
        warm_up = 0
        while a.requests_ok("ComputeFields") == 0 or b.requests_ok("ComputeFields") == 0:
            assert warm_up < 200, "200 calls and one server still got none"
            c.compute_fields(world, gain=False)
            warm_up += 1
        before_a, before_b = a.requests_ok("ComputeFields"), b.requests_ok("ComputeFields")
        for _ in range(12):
            c.compute_fields(world, gain=False)
        on_a, on_b = a.requests_ok("ComputeFields"), b.requests_ok("ComputeFields")
        # Every call answered once; both connected, round robin alternates.
        assert on_a + on_b == warm_up + 12
        assert abs((on_a - before_a) - (on_b - before_b)) <= 2, (on_a - before_a, on_b - before_b)
        b.stop()
        for _ in range(12):
            assert c.compute_fields(world, gain=False).nx == 50
        assert a.requests_ok("ComputeFields") == on_a + 12


def test_a_server_killed_mid_batch_costs_retries_not_the_batch(start_server):
    a, b = start_server(metrics=True), start_server(metrics=True)
    # Fine cells: each call computes long enough to be caught in flight.
    world = small_world(cell=0.5)
    with Client([a.address, b.address], timeout=120) as c, ThreadPoolExecutor(4) as pool:
        # Keep four calls in flight until b is caught computing (its
        # in-flight gauge says so), however fast the machine: those calls
        # die with the connection and must be retried on a.
        futures = []
        end = time.monotonic() + 60
        while b.metric("marcopolo_requests_in_flight") == 0 or b.requests_ok("ComputeFields") == 0:
            assert time.monotonic() < end, "b was never seen computing"
            while sum(not f.done() for f in futures) < 4:
                futures.append(pool.submit(c.compute_fields, world))
            time.sleep(0.005)
        b.process.kill()
        b.process.wait()
        futures += [pool.submit(c.compute_fields, world) for _ in range(8)]
        replies = [f.result() for f in futures]
    calls = len(futures)
    assert all(r.gain.shape == (3, 160, 200) for r in replies)
    assert all(r.p_track_k == replies[0].p_track_k for r in replies)
    # Every call b did not finish before it died was answered by a.
    assert a.requests_ok("ComputeFields") >= calls - b_answered_at_most(b, calls)


def b_answered_at_most(b, calls: int) -> int:
    """What b can have answered: its log has one line per answered request."""
    return min(calls, b.stderr().count(" ok request="))
