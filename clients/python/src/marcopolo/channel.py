"""One gRPC channel to one or several marcopolo servers: addresses parsed,
TLS or plaintext, the round-robin and retry service config, message
limits. `Client` calls the RPCs over it; this module knows no RPC.

Several addresses become one channel whose `round_robin` policy spreads
calls over the servers that are up (one subchannel each), and whose
retry policy sends a call that met UNAVAILABLE (a server going away) again,
to a server that is still there. Every marcopolo RPC is stateless and
idempotent, so a retry never does anything twice that matters."""

from __future__ import annotations

import ipaddress
import json
import socket
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from os import PathLike
from pathlib import Path

import grpc

#: The gRPC service config both clients load (the proto's
#: `marcopolo/v1/service_config.json`, which the package carries): round
#: robin over the servers, and the one retry policy of the idempotent calls
#: (every FieldService RPC, RenderGame and health; never CreateGame, Step
#: or CloseGame): how often a call is tried in all when a server answers
#: UNAVAILABLE, and the backoff between tries (randomised, exponential).
SERVICE_CONFIG = json.loads(resources.files("marcopolo.v1").joinpath("service_config.json").read_text())

#: The FieldService's retry policy in it.
RETRY_POLICY = next(
    m["retryPolicy"]
    for m in SERVICE_CONFIG["methodConfig"]
    if {"service": "marcopolo.v1.FieldService"} in m["name"]
)


@dataclass(frozen=True)
class Endpoint:
    """One server address: host (a name or an IP literal), port, and the
    scheme's word on TLS (True for https://, False for http://, None for none)."""

    host: str
    port: int
    tls: bool | None

    @property
    def hostport(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{host}:{self.port}"

    def ip_version(self) -> int | None:
        """4 or 6 for an IP literal, None for a host name."""
        try:
            return ipaddress.ip_address(self.host).version
        except ValueError:
            return None


def parse_address(text: str, name: str) -> Endpoint:
    """`HOST:PORT`, `[IPV6]:PORT`, optionally after `http://` or `https://`."""
    if not isinstance(text, str):
        raise TypeError(f"{name}: expected an address string, got {type(text).__name__}")
    rest, tls = text.strip(), None
    for scheme, scheme_tls in (("http://", False), ("https://", True)):
        if rest.lower().startswith(scheme):
            rest, tls = rest[len(scheme) :], scheme_tls
    rest = rest.rstrip("/")
    if rest.startswith("["):
        host, sep, port = rest[1:].partition("]:")
    else:
        host, sep, port = rest.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"{name}: expected HOST:PORT (optionally after http:// or https://), got {text!r}")
    return Endpoint(host, int(port), tls)


def target_of(endpoints: Sequence[Endpoint]) -> str:
    """The gRPC target naming every endpoint.

    One endpoint: `host:port` (the DNS resolver, which may itself give
    several addresses). Several: an `ipv4:` or `ipv6:` list; host names
    among them are resolved here, once.
    """
    if len(endpoints) == 1:
        return endpoints[0].hostport
    for version, scheme in ((4, "ipv4"), (6, "ipv6")):
        family = socket.AF_INET if version == 4 else socket.AF_INET6
        resolved = []
        for e in endpoints:
            if e.ip_version() == version:
                resolved.append(e)
            elif e.ip_version() is None:
                ip = _resolve(e.host, e.port, family)
                if ip is None:
                    break
                resolved.append(Endpoint(ip, e.port, e.tls))
            else:
                break
        else:
            return f"{scheme}:" + ",".join(e.hostport for e in resolved)
    raise ValueError(
        "address: the servers of a list must all be reachable over IPv4 or all over IPv6, got "
        + ", ".join(e.hostport for e in endpoints)
    )


def _resolve(host: str, port: int, family: int) -> str | None:
    try:
        infos = socket.getaddrinfo(host, port, family, socket.SOCK_STREAM)
    except socket.gaierror:
        return None
    return str(infos[0][4][0]) if infos else None


def open_channel(
    endpoints: Sequence[Endpoint],
    *,
    ca_file: str | PathLike[str] | None,
    client_cert_file: str | PathLike[str] | None,
    client_key_file: str | PathLike[str] | None,
) -> tuple[grpc.Channel, bool]:
    """The channel to `endpoints`, and whether it is TLS.

    TLS when a scheme says https:// or any of the files is given; the
    system's roots unless `ca_file`. A list's servers are checked against
    the name of the first one (they share a certificate for it).
    """
    tls_words = {e.tls for e in endpoints if e.tls is not None}
    if len(tls_words) > 1:
        raise ValueError("address: mixes http:// and https:// servers")
    wants_files = any(f is not None for f in (ca_file, client_cert_file, client_key_file))
    if (client_cert_file is None) != (client_key_file is None):
        raise ValueError("client_cert_file, client_key_file: give both for mutual TLS, or neither")
    if tls_words == {False} and wants_files:
        raise ValueError("address: http:// asks for plaintext, but the certificate files ask for TLS")
    tls = tls_words == {True} or wants_files
    options: list[tuple[str, object]] = [
        # The server bounds messages (serve --max-message-mib); no second,
        # smaller bound here (grpcio's default would be 4 MiB).
        ("grpc.max_receive_message_length", -1),
        ("grpc.max_send_message_length", -1),
        # An 8 MiB stream window, as the Rust client's: a Step's observation
        # (about 200 kB at W = 32) arrives without waiting on window updates.
        ("grpc.http2.lookahead_bytes", 8 << 20),
        ("grpc.enable_retries", 1),
        ("grpc.service_config", json.dumps(SERVICE_CONFIG)),
    ]
    target = target_of(endpoints)
    if len(endpoints) > 1:
        options.append(("grpc.default_authority", endpoints[0].hostport))
    if not tls:
        return grpc.insecure_channel(target, options=options), False
    credentials = grpc.ssl_channel_credentials(
        root_certificates=_read(ca_file, "ca_file"),
        private_key=_read(client_key_file, "client_key_file"),
        certificate_chain=_read(client_cert_file, "client_cert_file"),
    )
    return grpc.secure_channel(target, credentials, options=options), True


def _read(path: str | PathLike[str] | None, name: str) -> bytes | None:
    if path is None:
        return None
    try:
        return Path(path).read_bytes()
    except OSError as e:
        raise ValueError(f"{name}: cannot read {path}: {e.strerror or e}") from e
