"""Addresses and gRPC targets: what `Client` accepts as an address, and the
one target a list of servers becomes (no server needed)."""

from __future__ import annotations

import pytest

from marcopolo.channel import Endpoint, parse_address, target_of


@pytest.mark.parametrize(
    ("text", "endpoint"),
    [
        ("127.0.0.1:50051", Endpoint("127.0.0.1", 50051, None)),
        ("http://127.0.0.1:50051/", Endpoint("127.0.0.1", 50051, False)),
        ("HTTPS://example.org:443", Endpoint("example.org", 443, True)),
        ("[::1]:7", Endpoint("::1", 7, None)),
        ("https://[::1]:7", Endpoint("::1", 7, True)),
    ],
)
def test_addresses_parse(text, endpoint):
    assert parse_address(text, "address") == endpoint


@pytest.mark.parametrize(
    "text", ["localhost", "127.0.0.1:", ":80", "host:0", "host:65536", "host:x1", "[::1]"]
)
def test_bad_addresses_are_refused_naming_the_argument(text):
    with pytest.raises(ValueError, match=r"^address\[2\]: expected HOST:PORT"):
        parse_address(text, "address[2]")


def test_one_server_is_a_dns_target_and_several_an_address_list():
    assert target_of([parse_address("localhost:5", "a")]) == "localhost:5"
    assert target_of([parse_address("[::1]:5", "a")]) == "[::1]:5"
    two = [parse_address("127.0.0.1:5", "a"), parse_address("localhost:6", "b")]
    assert target_of(two) == "ipv4:127.0.0.1:5,127.0.0.1:6"
    assert target_of([parse_address("[::1]:5", "a"), parse_address("[::1]:6", "b")]) == "ipv6:[::1]:5,[::1]:6"
    with pytest.raises(ValueError, match="all be reachable over IPv4 or all over IPv6"):
        target_of([parse_address("127.0.0.1:5", "a"), parse_address("[::1]:6", "b")])


def test_the_retry_policy_is_the_protos_service_config_and_spares_the_game_calls() -> None:
    import json
    from pathlib import Path

    from marcopolo.channel import RETRY_POLICY, SERVICE_CONFIG

    repo = Path(__file__).resolve().parents[3] / "proto" / "marcopolo" / "v1" / "service_config.json"
    assert SERVICE_CONFIG == json.loads(repo.read_text())
    assert RETRY_POLICY["retryableStatusCodes"] == ["UNAVAILABLE"]
    named = [n for m in SERVICE_CONFIG["methodConfig"] for n in m["name"]]
    for never in ("CreateGame", "Step", "CloseGame"):
        assert {"service": "marcopolo.v1.GameService", "method": never} not in named
    assert {"service": "marcopolo.v1.GameService"} not in named
