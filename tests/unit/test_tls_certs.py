"""The cell's TLS certificates: what each one says, and a TLS handshake in memory with them.

The handshake runs Python's `ssl` over memory BIOs (no socket): the router's certificate
for a client that trusts the cell CA, a client certificate the router must verify.
"""

from __future__ import annotations

import ssl
from pathlib import Path

import pytest
import trustme
from cryptography import x509
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from shared.deployment.tls_certs import CellCerts, make_cell_certs
from shared.errors import ConfigError

USERS = ["routing_supervisor", "operator"]


@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory) -> CellCerts:
    """A cell's certificates for two users and a router on an address and a name."""
    return make_cell_certs(tmp_path_factory.mktemp("certs"), "lab", USERS, ["10.0.0.5", "cell1"])


def _cert(path: Path) -> x509.Certificate:
    return x509.load_pem_x509_certificate(path.read_bytes())


def _common_name(cert: x509.Certificate) -> str:
    return str(cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value)


def test_the_files_keep_their_names_and_the_keys_are_private(certs: CellCerts) -> None:
    folder = certs.ca.parent
    names = {p.name for p in certs.files()}
    expected = {"ca.pem", "ca.key", "router.pem", "router.key"}
    assert names == expected | {f"{u}.{e}" for u in USERS for e in ("pem", "key")}
    assert {p.name for p in folder.iterdir()} == names
    for path in certs.files():
        if path.suffix == ".key":
            assert path.stat().st_mode & 0o777 == 0o600
            assert path.read_bytes().startswith(b"-----BEGIN PRIVATE KEY-----")  # PKCS#8


def test_the_ca_signs_the_router_and_every_user(certs: CellCerts) -> None:
    ca = _cert(certs.ca)
    assert _common_name(ca) == "cableroute lab CA"
    assert ca.extensions.get_extension_for_class(x509.BasicConstraints).value.ca
    router = _cert(certs.router[0])
    router.verify_directly_issued_by(ca)
    san = router.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert [str(a) for a in san.get_values_for_type(x509.IPAddress)] == ["10.0.0.5"]
    assert san.get_values_for_type(x509.DNSName) == ["cell1"]
    usage = router.extensions.get_extension_for_class(x509.ExtendedKeyUsage).value
    assert list(usage) == [ExtendedKeyUsageOID.SERVER_AUTH]
    for user in USERS:
        cert = _cert(certs.clients[user][0])
        cert.verify_directly_issued_by(ca)
        assert _common_name(cert) == user
        usage = cert.extensions.get_extension_for_class(x509.ExtendedKeyUsage).value
        assert list(usage) == [ExtendedKeyUsageOID.CLIENT_AUTH]
        assert not cert.extensions.get_extension_for_class(x509.BasicConstraints).value.ca
        key = serialization.load_pem_private_key(certs.clients[user][1].read_bytes(), None)
        assert isinstance(key, ec.EllipticCurvePrivateKey)
        assert key.curve.name == "secp256r1"
        assert key.public_key() == cert.public_key()


def _handshake(server: ssl.SSLContext, client: ssl.SSLContext, host: str) -> None:
    """A TLS handshake between two memory endpoints; ssl.SSLError when either refuses."""
    s_in, s_out, c_in, c_out = (ssl.MemoryBIO() for _ in range(4))
    srv = server.wrap_bio(s_in, s_out, server_side=True)
    cli = client.wrap_bio(c_in, c_out, server_hostname=host)
    done = {"server": False, "client": False}
    for _ in range(20):
        for name, end in (("client", cli), ("server", srv)):
            if not done[name]:
                try:
                    end.do_handshake()
                    done[name] = True
                except ssl.SSLWantReadError:
                    pass
        s_in.write(c_out.read())
        c_in.write(s_out.read())
        if all(done.values()):
            cli.write(b"ping")
            s_in.write(c_out.read())
            assert srv.read(4) == b"ping"  # the server reads only after verifying the client
            return
    raise AssertionError("the handshake did not finish")


def _router(certs: CellCerts) -> ssl.SSLContext:
    server = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    server.load_cert_chain(*certs.router)
    server.load_verify_locations(certs.ca)
    server.verify_mode = ssl.CERT_REQUIRED
    return server


def test_a_user_of_the_cell_completes_mutual_tls(certs: CellCerts) -> None:
    client = ssl.create_default_context(cafile=str(certs.ca))
    client.load_cert_chain(*certs.clients["operator"])
    _handshake(_router(certs), client, "cell1")
    _handshake(_router(certs), client, "10.0.0.5")
    with pytest.raises(ssl.SSLCertVerificationError, match="match"):
        _handshake(_router(certs), client, "elsewhere")


def test_a_client_of_another_ca_is_refused(certs: CellCerts, tmp_path: Path) -> None:
    other = trustme.CA()
    stranger = other.issue_cert("operator")
    cert, key = tmp_path / "stranger.pem", tmp_path / "stranger.key"
    stranger.cert_chain_pems[0].write_to_path(str(cert))
    stranger.private_key_pem.write_to_path(str(key))
    client = ssl.create_default_context(cafile=str(certs.ca))
    client.load_cert_chain(cert, key)
    with pytest.raises(ssl.SSLCertVerificationError, match="unable to get local issuer"):
        _handshake(_router(certs), client, "cell1")


def test_bad_input_is_refused_with_a_clear_message(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="at least one host"):
        make_cell_certs(tmp_path, "lab", USERS, [])
    with pytest.raises(ValueError, match="user 'Bad User'"):
        make_cell_certs(tmp_path, "lab", ["Bad User"], ["127.0.0.1"])
