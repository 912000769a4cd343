"""The cell's Zenoh router as a systemd service: a Python session in mode "router".

It loads the router's JSON5 file (deploy/zenoh/router.json5, made by `cableroute deploy
zenoh`), takes the credentials dictionary and the TLS key from `$CREDENTIALS_DIRECTORY`
(`credentials.txt`, `router.key`) when systemd passes them (`LoadCredential=`), opens
the session, sends READY=1 and feeds the watchdog from the event loop while the session is
open. `--listen` replaces the file's endpoints; `--connect` links this router to another
router (a cell across hosts: the robot side's own router joined to the cell's router, so
the robot side keeps talking to itself when the link between the hosts fails); it logs in
there as CABLEROUTE_ZENOH_USER with CABLEROUTE_ZENOH_PASSWORD when they are set.
SIGTERM/SIGINT: STOPPING=1, close, exit 0. A bad configuration (unreadable file, not a
router, missing dictionary) exits 78 (EX_CONFIG, not retried); a session that cannot open
(port taken) exits 1.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import logging
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

import zenoh

from shared.deployment.systemd_units import ROUTER_KEY_CREDENTIAL
from shared.deployment.zenoh_credentials import DICTIONARY_FILE, PASSWORD_ENV, USER_ENV
from shared.deployment.zenoh_link import log_in
from shared.errors import ConfigError
from shared.logs import setup_logging
from shared.runtime import EXIT_CONFIG, EXIT_FAILURE, EXIT_OK
from shared.sdnotify import notify, watchdog_period_s

log = logging.getLogger("cableroute.router")

CONFIG_ENV = "CABLEROUTE_ROUTER_CONFIG"
CREDENTIALS_DIRECTORY_ENV = "CREDENTIALS_DIRECTORY"  # set by systemd for LoadCredential=
IDLE_PERIOD_S = 1.0
DICTIONARY_KEY = "transport/auth/usrpwd/dictionary_file"
TLS_KEY_KEY = "transport/link/tls/listen_private_key"
# Files systemd passes with LoadCredential= replace the configuration's paths.
PASSED_CREDENTIALS = ((DICTIONARY_FILE, DICTIONARY_KEY), (ROUTER_KEY_CREDENTIAL, TLS_KEY_KEY))


def load_config(
    path: Path, listen: Sequence[str] = (), connect: Sequence[str] = ()
) -> zenoh.Config:
    """The router's configuration from `path`, checked; `listen`/`connect` replace its endpoints."""
    try:
        conf = zenoh.Config.from_file(str(path))
    except (OSError, zenoh.ZError) as exc:
        raise ConfigError(f"{path}: cannot load the router configuration: {exc}") from None
    if json.loads(conf.get_json("mode")) != "router":
        raise ConfigError(f'{path}: mode must be "router"')
    if listen:
        conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if connect:
        conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
    if not json.loads(conf.get_json("listen/endpoints")):
        raise ConfigError(f"{path}: listen/endpoints is empty")
    cred_dir = os.environ.get(CREDENTIALS_DIRECTORY_ENV)
    for credential, key in PASSED_CREDENTIALS:
        passed = Path(cred_dir) / credential if cred_dir else None
        if passed is not None and passed.is_file():
            conf.insert_json5(key, json.dumps(str(passed)))
    user, password = os.environ.get(USER_ENV), os.environ.get(PASSWORD_ENV)
    if user and json.loads(conf.get_json("connect/endpoints")):
        if not password:
            raise ConfigError(f"{USER_ENV}={user} without {PASSWORD_ENV}")
        log_in(conf, user, password)
    for what, key in (("credentials dictionary", DICTIONARY_KEY), ("TLS key", TLS_KEY_KEY)):
        file = json.loads(conf.get_json(key))
        if file is not None and not os.access(file, os.R_OK):
            raise ConfigError(f"{path}: {what} {file} is not readable")
    return conf


async def serve(conf: zenoh.Config, stop: asyncio.Event) -> int:
    """Run the router until `stop` is set; the exit code."""
    try:
        session = await asyncio.to_thread(zenoh.open, conf)
    except zenoh.ZError as exc:
        log.error("cannot open the router", extra={"error": str(exc)})
        return EXIT_FAILURE
    endpoints = json.loads(conf.get_json("listen/endpoints"))
    acl = json.loads(conf.get_json("access_control/enabled"))
    connect = json.loads(conf.get_json("connect/endpoints"))
    login = json.loads(conf.get_json("transport/auth/usrpwd/user"))
    log.info(
        "router up",
        extra={"endpoints": endpoints, "connect": connect, "login": login, "access_control": acl},
    )
    notify(f"READY=1\nSTATUS=routing on {', '.join(endpoints)}")
    period_s = watchdog_period_s() or IDLE_PERIOD_S
    loop = asyncio.get_running_loop()
    deadline = loop.time()
    try:
        while not stop.is_set():
            if session.is_closed():
                log.error("router session closed by itself")
                return EXIT_FAILURE
            notify("WATCHDOG=1")
            deadline += period_s
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), max(deadline - loop.time(), 0.0))
    finally:
        notify("STOPPING=1")
        session.close()  # type: ignore[no-untyped-call]
        log.info("router down")
    return EXIT_OK


async def _run(conf: zenoh.Config) -> int:
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    return await serve(conf, stop)


def _parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="cableroute router", description="the cell's router")
    parser.add_argument(
        "--config", default=os.environ.get(CONFIG_ENV), help=f"router JSON5 file (or ${CONFIG_ENV})"
    )
    parser.add_argument(
        "--listen", action="append", default=[], help="endpoint to listen on (replaces the file's)"
    )
    parser.add_argument(
        "--connect",
        action="append",
        default=[],
        help="another router to link to (replaces the file's connect endpoints)",
    )
    parser.add_argument("--log-format", choices=("json", "text"), default="json")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> NoReturn:
    """Entry point of `python -m services.router` and `cableroute router`."""
    args = _parse_args(argv)
    setup_logging("router", "INFO", args.log_format)
    try:
        if not args.config:
            raise ConfigError(f"no router configuration: pass --config or set ${CONFIG_ENV}")
        conf = load_config(Path(args.config), args.listen, args.connect)
    except ConfigError as exc:
        log.error("bad configuration", extra={"error": str(exc)})
        sys.exit(EXIT_CONFIG)
    sys.exit(asyncio.run(_run(conf)))
