"""A show's own certificate authority and one key and certificate per role, made with `cryptography` (no crypto here).

Every role gets a certificate whose common name is its role name (`hub`, `recorder`, `viewer`, `host-<NAME>`): the
hub's router matches access-control subjects by that name (mutual TLS, `cert_common_names`). Every certificate may be
used both as a TLS server and a client (a hub is a router, or a client of a separate `zenohd`), and names the hub's
addresses (always 127.0.0.1 and localhost, plus the host of `--listen`), so the same files work in every deployment.
Private keys are written mode 0600, certificates 0644; everything goes through a temporary file and a rename.
"""

from __future__ import annotations

import datetime
import ipaddress
import os
from dataclasses import dataclass
from pathlib import Path

from swarical.files import atomic_output

VALID_DAYS = 365
KEY_MODE = 0o600
CERT_MODE = 0o644


@dataclass(frozen=True)
class Issued:
    """A key and its certificate, as PEM bytes."""

    key_pem: bytes
    cert_pem: bytes


def _name(common_name: str):
    from cryptography import x509
    from cryptography.x509.oid import NameOID

    return x509.Name([x509.NameAttribute(NameOID.ORGANIZATION_NAME, "swarical show"),
                      x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _key():
    from cryptography.hazmat.primitives.asymmetric import ec

    return ec.generate_private_key(ec.SECP256R1())


def _pem(key) -> bytes:
    from cryptography.hazmat.primitives import serialization

    return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                             serialization.NoEncryption())


def _window() -> tuple[datetime.datetime, datetime.datetime]:
    now = datetime.datetime.now(datetime.UTC)
    return now - datetime.timedelta(minutes=5), now + datetime.timedelta(days=VALID_DAYS)


def make_ca(common_name: str) -> tuple[object, Issued]:
    """A self-signed certificate authority: (its private key object, its PEMs)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes

    key = _key()
    start, end = _window()
    cert = (x509.CertificateBuilder().subject_name(_name(common_name)).issuer_name(_name(common_name))
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(start).not_valid_after(end)
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .add_extension(x509.KeyUsage(digital_signature=True, key_cert_sign=True, crl_sign=True,
                                         content_commitment=False, key_encipherment=False, data_encipherment=False,
                                         key_agreement=False, encipher_only=False, decipher_only=False), critical=True)
            .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
            .sign(key, hashes.SHA256()))
    from cryptography.hazmat.primitives import serialization

    return key, Issued(_pem(key), cert.public_bytes(serialization.Encoding.PEM))


def issue(ca_key, ca_cert_pem: bytes, common_name: str, hosts: tuple[str, ...]) -> Issued:
    """A key and a certificate for `common_name`, signed by the CA, valid for TLS server and client use at `hosts`
    (IP addresses or DNS names)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.x509.oid import ExtendedKeyUsageOID

    ca_cert = x509.load_pem_x509_certificate(ca_cert_pem)
    key = _key()
    start, end = _window()
    names: list[x509.GeneralName] = []
    for host in dict.fromkeys(hosts):
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(host)))
        except ValueError:
            names.append(x509.DNSName(host))
    cert = (x509.CertificateBuilder().subject_name(_name(common_name)).issuer_name(ca_cert.subject)
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(start).not_valid_after(end)
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(x509.SubjectAlternativeName(names), critical=False)
            .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]),
                           critical=False)
            .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), critical=False)
            .sign(ca_key, hashes.SHA256()))
    return Issued(_pem(key), cert.public_bytes(serialization.Encoding.PEM))


def write_pair(directory: Path, stem: str, issued: Issued) -> tuple[Path, Path]:
    """`DIR/<stem>.key` (0600) and `DIR/<stem>.pem` (0644), each written atomically; returns (key, cert) paths."""
    key_path, cert_path = directory / f"{stem}.key", directory / f"{stem}.pem"
    write_file(key_path, issued.key_pem, KEY_MODE)
    write_file(cert_path, issued.cert_pem, CERT_MODE)
    return key_path, cert_path


def write_file(path: Path, data: bytes, mode: int) -> None:
    """Write `data` through a temporary file with `mode` set before any byte is written, then rename."""
    with atomic_output(path) as tmp:
        os.chmod(tmp, mode)
        tmp.write_bytes(data)
