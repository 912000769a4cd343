"""Zenoh user/password credentials of a cell: the router's dictionary, one env file per user.

`write_credentials(out_dir, users)` writes, all mode 0600:
- `credentials.txt`: `user:password` per line, the router's `dictionary_file`;
- `<user>.env`: `CABLEROUTE_ZENOH_USER=` and `CABLEROUTE_ZENOH_PASSWORD=` for that user
  only (systemd reads it as root through `EnvironmentFile=`; the service never needs to).
`write_login(out_dir, user, password)` writes one `<user>.env` (the robot host's router's
login to the cell PC's router, for a cell on two hosts).
Passwords are 32 random URL-safe characters from `secrets`; they never go into the repo.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Mapping, Sequence
from pathlib import Path

from shared.errors import ConfigError
from shared.keys import check_name

DICTIONARY_FILE = "credentials.txt"
USER_ENV = "CABLEROUTE_ZENOH_USER"
PASSWORD_ENV = "CABLEROUTE_ZENOH_PASSWORD"


def new_passwords(users: Sequence[str]) -> dict[str, str]:
    """A fresh random password per user (no ':' or newline: safe in the dictionary)."""
    if len(set(users)) != len(users):
        raise ValueError(f"duplicate users in {list(users)}")
    return {check_name("user", u): secrets.token_urlsafe(24) for u in users}


def user_env(user: str, password: str) -> dict[str, str]:
    """The environment a service needs to log in to the router as `user`."""
    return {USER_ENV: user, PASSWORD_ENV: password}


def _write_private(path: Path, text: str) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(text)
    os.chmod(path, 0o600)  # an existing file keeps its mode through O_CREAT


def _folder(out_dir: Path) -> Path:
    try:
        out_dir.mkdir(parents=True, exist_ok=True, mode=0o700)
    except OSError as exc:
        raise ConfigError(f"{out_dir}: cannot create: {exc.strerror}") from None
    return out_dir


def write_login(out_dir: Path, user: str, password: str) -> Path:
    """Write `<user>.env` (the login of one user) into `out_dir`; its path."""
    path = _folder(out_dir) / f"{check_name('user', user)}.env"
    _write_private(path, "".join(f"{k}={v}\n" for k, v in user_env(user, password).items()))
    return path


def write_credentials(out_dir: Path, passwords: Mapping[str, str]) -> Path:
    """Write the dictionary and the per-user env files into `out_dir`; the dictionary's path."""
    dictionary = _folder(out_dir) / DICTIONARY_FILE
    _write_private(dictionary, "".join(f"{u}:{p}\n" for u, p in passwords.items()))
    for user, password in passwords.items():
        write_login(out_dir, user, password)
    return dictionary


def read_dictionary(path: Path) -> dict[str, str]:
    """The `user:password` lines of a dictionary file."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the credentials: {exc.strerror}") from None
    out: dict[str, str] = {}
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        user, sep, password = line.partition(":")
        if not sep or not user or not password:
            raise ConfigError(f"{path}:{number}: expected user:password")
        out[user] = password
    return out
