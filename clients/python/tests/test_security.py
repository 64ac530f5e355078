"""TLS and bearer tokens against real servers (`serve --tls-cert --tls-key
[--tls-client-ca] [--auth-token-file]`), with certificates made by
trustme: the right CA works and a wrong one fails, mutual TLS needs the
client's certificate, and a server with tokens refuses a call without the
right one (UNAUTHENTICATED) while health stays open."""

from __future__ import annotations

from pathlib import Path

import grpc
import pytest
import trustme

import marcopolo
from marcopolo import Client

from worlds import small_world


class Pki:
    """A server CA, a server certificate for 127.0.0.1 and localhost, a
    client CA with a client certificate, and a CA nobody uses; as files."""

    def __init__(self, directory: Path) -> None:
        self.dir = directory
        server_ca, client_ca, other_ca = trustme.CA(), trustme.CA(), trustme.CA()
        server = server_ca.issue_cert("127.0.0.1", "localhost")
        client = client_ca.issue_cert("client.marcopolo.test")
        self.ca = self._write("ca.pem", server_ca.cert_pem.bytes())
        self.other_ca = self._write("other-ca.pem", other_ca.cert_pem.bytes())
        self.server_cert = self._write("server.pem", b"".join(p.bytes() for p in server.cert_chain_pems))
        self.server_key = self._write("server.key", server.private_key_pem.bytes())
        self.client_ca = self._write("client-ca.pem", client_ca.cert_pem.bytes())
        self.client_cert = self._write("client.pem", b"".join(p.bytes() for p in client.cert_chain_pems))
        self.client_key = self._write("client.key", client.private_key_pem.bytes())

    def _write(self, name: str, data: bytes) -> Path:
        path = self.dir / name
        path.write_bytes(data)
        return path

    def server_args(self, *, mutual: bool = False) -> list[str]:
        args = ["--tls-cert", str(self.server_cert), "--tls-key", str(self.server_key)]
        return args + (["--tls-client-ca", str(self.client_ca)] if mutual else [])


@pytest.fixture(scope="module")
def pki(tmp_path_factory) -> Pki:
    return Pki(tmp_path_factory.mktemp("pki"))


def port_of(server) -> str:
    return server.address.rsplit(":", 1)[1]


def refused(call) -> marcopolo.ServiceError:
    with pytest.raises(marcopolo.ServiceError) as caught:
        call()
    return caught.value


def test_tls_with_the_right_ca_works_and_a_wrong_ca_fails(start_server, pki):
    server = start_server(*pki.server_args())
    world = small_world()
    # The certificate names 127.0.0.1 and localhost: both check out.
    for address in (f"127.0.0.1:{port_of(server)}", f"https://localhost:{port_of(server)}"):
        with Client(address, ca_file=pki.ca, timeout=60) as c:
            assert repr(c).endswith("tls=True, timeout=60.0)")
            assert c.compute_fields(world, gain=False).nx == 50
    with Client(server.address, ca_file=pki.other_ca, timeout=10) as c:
        assert refused(lambda: c.compute_fields(world, gain=False)).code == grpc.StatusCode.UNAVAILABLE
    with Client(server.address, timeout=10) as c:  # plaintext to a TLS server
        assert refused(lambda: c.compute_fields(world, gain=False)).code == grpc.StatusCode.UNAVAILABLE


def test_mutual_tls_needs_the_clients_certificate(start_server, pki):
    server = start_server(*pki.server_args(mutual=True))
    world = small_world()
    with Client(
        server.address,
        ca_file=pki.ca,
        client_cert_file=pki.client_cert,
        client_key_file=pki.client_key,
        timeout=60,
    ) as c:
        assert c.compute_fields(world, gain=False).nx == 50
    with Client(server.address, ca_file=pki.ca, timeout=10) as c:
        assert refused(lambda: c.compute_fields(world, gain=False)).code == grpc.StatusCode.UNAVAILABLE


def test_a_server_with_tokens_wants_one_of_them(start_server, pki, tmp_path):
    tokens = tmp_path / "tokens"
    tokens.write_text("# the tokens of this test\nfirst-token-123\n\nsecond-token-456\n")
    server = start_server(*pki.server_args(), "--auth-token-file", str(tokens))
    world = small_world()
    with Client(server.address, ca_file=pki.ca, timeout=60) as c:
        e = refused(lambda: c.compute_fields(world, gain=False))
        assert e.code == grpc.StatusCode.UNAUTHENTICATED
        # Health needs no token (probes have none).
        assert c.health() == "SERVING"
    with Client(server.address, ca_file=pki.ca, token="wrong-token", timeout=60) as c:
        e = refused(lambda: c.compute_fields(world, gain=False))
        assert e.code == grpc.StatusCode.UNAUTHENTICATED
        assert "wrong-token" not in str(e)
    for token in ("first-token-123", "second-token-456"):
        with Client(server.address, ca_file=pki.ca, token=token, timeout=60) as c:
            assert c.compute_fields(world, gain=False).nx == 50
            assert token not in repr(c)
    # The token is no secret of TLS: plaintext on loopback carries it too.
    plain = start_server("--auth-token-file", str(tokens))
    with Client(plain.address, token="first-token-123", timeout=60) as c:
        assert c.compute_fields(world, gain=False).nx == 50
    with Client(plain.address, timeout=60) as c:
        assert refused(lambda: c.compute_fields(world, gain=False)).code == grpc.StatusCode.UNAUTHENTICATED


def test_a_list_of_tls_servers_is_checked_against_the_first_name(start_server, pki):
    # Both serve the certificate for 127.0.0.1 and localhost; the list's
    # channel checks each against the first address's host, localhost.
    a = start_server(*pki.server_args(), metrics=True)
    b = start_server(*pki.server_args(), metrics=True)
    with Client([f"localhost:{port_of(a)}", b.address], ca_file=pki.ca, timeout=60) as c:
        # A server whose handshake failed would get no call: both must.
        calls = 0
        while a.requests_ok("ComputeFields") == 0 or b.requests_ok("ComputeFields") == 0:
            assert calls < 200, "200 calls and one TLS server still got none"
            assert c.compute_fields(small_world(), gain=False).nx == 50
            calls += 1
    assert a.requests_ok("ComputeFields") + b.requests_ok("ComputeFields") == calls
