"""TLS certificates of a cell, made in-process with the `cryptography` package.

`make_cell_certs(out_dir, cell, users, hosts)` writes a cell CA (`ca.pem`, `ca.key`), the
router's certificate for `hosts` (`router.pem`/`router.key`, serverAuth, subjectAltName
for each address or name) and one client certificate per user (`<user>.pem`/`<user>.key`,
clientAuth, common name = the user, which access control can match as
`cert_common_names`). EC P-256 keys, PKCS#8 PEM, mode 0600; ECDSA with SHA-256. Keep
`ca.key` off the cell PC.
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from shared.errors import ConfigError
from shared.keys import check_name

CA_DAYS = 3650
LEAF_DAYS = 825
ROUTER_NAME = "router"
CLOCK_SKEW = dt.timedelta(hours=1)
"""Certificates are valid from this long before they are made: a host whose clock is a
little behind still accepts them."""


@dataclass(frozen=True)
class CellCerts:
    """Where the certificates of a cell were written."""

    ca: Path
    ca_key: Path
    router: tuple[Path, Path]  # certificate, key
    clients: dict[str, tuple[Path, Path]]

    def files(self) -> list[Path]:
        """Every file written."""
        out = [self.ca, self.ca_key, *self.router]
        for cert, key in self.clients.values():
            out += [cert, key]
        return out


@dataclass(frozen=True)
class _Issuer:
    cert: x509.Certificate
    key: ec.EllipticCurvePrivateKey


def _san(host: str) -> x509.GeneralName:
    try:
        return x509.IPAddress(ipaddress.ip_address(host))
    except ValueError:
        return x509.DNSName(host)


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _usage(*, sign_certs: bool) -> x509.KeyUsage:
    return x509.KeyUsage(
        digital_signature=not sign_certs,
        content_commitment=False,
        key_encipherment=False,
        data_encipherment=False,
        key_agreement=False,
        key_cert_sign=sign_certs,
        crl_sign=sign_certs,
        encipher_only=False,
        decipher_only=False,
    )


def _write(path: Path, data: bytes, mode: int) -> None:
    """Write `data` to a file created with `mode` (replacing one that is there)."""
    path.unlink(missing_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
    with os.fdopen(fd, "wb") as f:
        f.write(data)


def _save(
    out: Path, name: str, cert: x509.Certificate, key: ec.EllipticCurvePrivateKey
) -> tuple[Path, Path]:
    pem, key_file = out / f"{name}.pem", out / f"{name}.key"
    _write(pem, cert.public_bytes(serialization.Encoding.PEM), 0o644)
    private = key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )
    _write(key_file, private, 0o600)
    return pem, key_file


def _ca(cell: str, now: dt.datetime) -> _Issuer:
    key = ec.generate_private_key(ec.SECP256R1())
    subject = _name(f"cableroute {cell} CA")
    public = key.public_key()
    cert = (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(subject)
        .public_key(public)
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - CLOCK_SKEW)
        .not_valid_after(now + dt.timedelta(days=CA_DAYS))
        .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
        .add_extension(_usage(sign_certs=True), critical=True)
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(public), critical=False)
        .sign(key, hashes.SHA256())
    )
    return _Issuer(cert, key)


def _leaf(
    issuer: _Issuer,
    name: str,
    purpose: x509.ObjectIdentifier,
    alt_names: Sequence[x509.GeneralName],
    now: dt.datetime,
) -> tuple[x509.Certificate, ec.EllipticCurvePrivateKey]:
    key = ec.generate_private_key(ec.SECP256R1())
    public = key.public_key()
    ca_public = issuer.cert.public_key()
    if not isinstance(ca_public, ec.EllipticCurvePublicKey):
        raise ConfigError("the cell CA's key is not an EC key")
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(name))
        .issuer_name(issuer.cert.subject)
        .public_key(public)
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - CLOCK_SKEW)
        .not_valid_after(now + dt.timedelta(days=LEAF_DAYS))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(_usage(sign_certs=False), critical=True)
        .add_extension(x509.ExtendedKeyUsage([purpose]), critical=False)
        .add_extension(x509.SubjectAlternativeName(list(alt_names)), critical=False)
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(public), critical=False)
        .add_extension(
            x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_public), critical=False
        )
        .sign(issuer.key, hashes.SHA256())
    )
    return cert, key


def make_cell_certs(
    out_dir: Path, cell: str, users: Sequence[str], hosts: Sequence[str]
) -> CellCerts:
    """A CA, the router's certificate for `hosts` and a client certificate per user."""
    check_name("cell", cell)
    if not hosts:
        raise ConfigError("the router certificate needs at least one host")
    for user in users:
        check_name("user", user)
    out_dir.mkdir(parents=True, exist_ok=True, mode=0o700)
    now = dt.datetime.now(dt.UTC)
    issuer = _ca(cell, now)
    ca, ca_key = _save(out_dir, "ca", issuer.cert, issuer.key)
    server = ExtendedKeyUsageOID.SERVER_AUTH
    router = _save(
        out_dir, ROUTER_NAME, *_leaf(issuer, ROUTER_NAME, server, [_san(h) for h in hosts], now)
    )
    client = ExtendedKeyUsageOID.CLIENT_AUTH
    clients = {
        user: _save(out_dir, user, *_leaf(issuer, user, client, [x509.DNSName(user)], now))
        for user in users
    }
    return CellCerts(ca, ca_key, router, clients)
