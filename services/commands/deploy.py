"""`cableroute deploy units|zenoh|credentials|certs` and `cableroute router`.

- `deploy units --prefix DIR [-f GRAPH]`: the systemd units of a graph file
  (shared/deployment/systemd_units.py; with the graph's settings, its settings.yaml beside them);
- `deploy zenoh --out DIR`: the router's JSON5 with its access control
  (shared/deployment/zenoh_acl.py); with `--two-hosts cell_pc|robot --link ENDPOINT`
  that host's router of a cell on two hosts (shared/deployment/zenoh_link.py);
- `deploy credentials --out DIR`: fresh passwords, the router's dictionary and one env
  file per user (shared/deployment/zenoh_credentials.py); with `--two-hosts`, one folder
  per host, and the robot host's router's login;
- `deploy certs --out DIR`: a cell CA, the router's and every user's TLS certificate
  (shared/deployment/tls_certs.py, with the cryptography package);
- `router --config FILE`: run the cell's Zenoh router (services/router).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path, PurePosixPath

from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, fail, run_service_main
from services.commands.outputs import output_folder
from services.commands.packaged import DEFAULT_GRAPH, graph_file
from shared.deployment.graph_env import settings_yaml
from shared.deployment.service_table import Graph, load_graph
from shared.deployment.systemd_units import (
    DEFAULT_CONFIG_DIR,
    DEFAULT_VENV,
    TLS_KEY_CREDENTIAL,
    InstallLayout,
    credential_path,
    render_units,
)
from shared.deployment.tls_certs import make_cell_certs
from shared.deployment.zenoh_acl import (
    RouterTls,
    render_client_tls_json5,
    render_router_json5,
    users,
)
from shared.deployment.zenoh_credentials import new_passwords, write_credentials
from shared.deployment.zenoh_link import (
    HOSTS,
    LINK_USER,
    ROBOT_SIDE,
    dictionary_of,
    render_link_router_json5,
    write_two_host_credentials,
)
from shared.errors import ConfigError

DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
DEFAULT_TLS_LISTEN = "tls/127.0.0.1:7447"
UNIT_GLOBS = ("cableroute-*.service", "cableroute.target")


def _graph(args: argparse.Namespace) -> Graph:
    return load_graph(Path(args.file) if args.file else graph_file())


def write_units(prefix: Path, layout: InstallLayout, graph: Graph) -> list[Path]:
    """Write every unit into `prefix`, remove stale cableroute units there; the paths (and
    the graph's settings file, to install as <config-dir>/settings.yaml)."""
    units = render_units(layout, graph)
    prefix.mkdir(parents=True, exist_ok=True)
    for pattern in UNIT_GLOBS:
        for stale in prefix.glob(pattern):
            if stale.name not in units:
                stale.unlink()
    written = []
    for name, text in units.items():
        path = prefix / name
        path.write_text(text, encoding="utf-8")
        written.append(path)
    settings = settings_yaml(graph)
    if settings is not None:
        path = prefix / layout.settings_file.name
        path.write_text(settings, encoding="utf-8")
        written.append(path)
    return written


def _units(args: argparse.Namespace) -> int:
    graph = _graph(args)
    layout = InstallLayout(
        venv=PurePosixPath(args.venv),
        config_dir=PurePosixPath(args.config_dir),
        user=args.user,
        cell=args.cell or graph.cell,
        tls=args.tls,
    )
    for path in write_units(Path(args.prefix), layout, graph):
        print(path)
    print(f"install {graph.cell_file} as {layout.cell_file(graph)}")
    return EXIT_DONE


def _two_hosts_zenoh(args: argparse.Namespace, graph: Graph, layout: InstallLayout) -> str:
    if args.tls:
        raise ConfigError("--two-hosts: TLS on the link is not supported; see deploy/zenoh")
    if not args.link:
        raise ConfigError("--two-hosts needs --link, the cell PC's endpoint for the link")
    default = [args.link, DEFAULT_LISTEN] if args.two_hosts == "cell_pc" else [DEFAULT_LISTEN]
    return render_link_router_json5(
        layout.cell,
        args.two_hosts,
        args.listen or default,
        layout.router_credentials,
        args.link,
        link_interface=args.link_interface,
        services=graph.names,
        robot_side=args.robot_side or ROBOT_SIDE,
    )


def _zenoh(args: argparse.Namespace) -> int:
    out = output_folder(args.out)
    graph = _graph(args)
    cell = args.cell or graph.cell
    layout = InstallLayout(config_dir=PurePosixPath(args.config_dir), cell=cell)
    if args.two_hosts:
        path = out / "router.json5"
        path.write_text(_two_hosts_zenoh(args, graph, layout), encoding="utf-8")
        print(path)
        return EXIT_DONE
    tls = None
    if args.tls:
        tls = RouterTls(
            layout.tls_dir / "ca.pem", layout.tls_dir / "router.pem", layout.tls_dir / "router.key"
        )
    listen = args.listen or [DEFAULT_TLS_LISTEN if args.tls else DEFAULT_LISTEN]
    text = render_router_json5(
        cell,
        listen,
        layout.router_credentials,
        users(graph.names),
        tls=tls,
        subject=args.subjects,
    )
    path = out / "router.json5"
    path.write_text(text, encoding="utf-8")
    print(path)
    return EXIT_DONE


def _two_hosts_credentials(out: Path, graph: Graph, robot_side: list[str] | None) -> None:
    write_two_host_credentials(out, graph.names, robot_side or ROBOT_SIDE)
    for host in HOSTS:
        print(f"{dictionary_of(out, host)}  (the {host} router's dictionary; its users' .env)")
    print(f"{out / 'robot' / LINK_USER}.env  (the robot host's router's login: EnvironmentFile=)")


def _credentials(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if args.two_hosts:
        _two_hosts_credentials(out, _graph(args), args.robot_side)
        return EXIT_DONE
    names = users(_graph(args).names)
    dictionary = write_credentials(out, new_passwords(names))
    print(f"{dictionary}  (the router's dictionary; install as <config-dir>/zenoh/)")
    for user in names:
        print(f"{out / (user + '.env')}  (install as <config-dir>/credentials/)")
    return EXIT_DONE


def _certs(args: argparse.Namespace) -> int:
    out = Path(args.out)
    graph = _graph(args)
    names = users(graph.names)
    certs = make_cell_certs(out, args.cell or graph.cell, names, args.host or ["127.0.0.1"])
    for path in certs.files():
        print(path)
    tls_dir = InstallLayout(config_dir=PurePosixPath(args.config_dir)).tls_dir
    services = set(graph.names)
    for user in names:
        # A service reads its key as a systemd credential; a shell user from the directory.
        key = credential_path(user, TLS_KEY_CREDENTIAL) if user in services else None
        text = render_client_tls_json5(
            user, tls_dir / "ca.pem", tls_dir / f"{user}.pem", key or tls_dir / f"{user}.key"
        )
        path = out / f"{user}.json5"
        path.write_text(text, encoding="utf-8")
        print(path)
    return EXIT_DONE


def _router(args: argparse.Namespace) -> int:
    from services.router.app import main

    argv = ["--config", args.config] if args.config else []
    for endpoint in args.listen:
        argv += ["--listen", endpoint]
    return run_service_main(main, argv)  # 78, a bad configuration, is reported as 2


def _cell_arg(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cell", help="cell name (default the graph's, cell1 in sim.yaml)")


def _graph_arg(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "-f", "--file", metavar="GRAPH", help=f"graph file (default the shipped {DEFAULT_GRAPH})"
    )


def _robot_side_arg(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--robot-side",
        action="append",
        metavar="SERVICE",
        help=f"--two-hosts: a service on the robot host (repeat; default {' '.join(ROBOT_SIDE)})",
    )


def _config_dir_arg(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config-dir",
        default=str(DEFAULT_CONFIG_DIR),
        help=f"the cell's configuration directory on the PC (default {DEFAULT_CONFIG_DIR})",
    )


def _checked(func: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        try:
            return func(args)
        except (ConfigError, ValueError) as exc:
            return fail(f"deploy {args.what}", exc, EXIT_BAD_INPUT)

    return run


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `deploy` (units, zenoh, credentials, certs) and `router`."""
    deploy = sub.add_parser("deploy", help="write systemd units, Zenoh config, credentials, certs")
    what = deploy.add_subparsers(dest="what", required=True, metavar="WHAT")

    units = what.add_parser("units", help="systemd units from a graph file")
    units.add_argument("--prefix", required=True, help="directory to write the units into")
    units.add_argument("--venv", default=str(DEFAULT_VENV), help=f"installed venv ({DEFAULT_VENV})")
    units.add_argument("--user", help="run every unit as USER (default: a DynamicUser per unit)")
    units.add_argument("--tls", action="store_true", help="pass each unit its TLS key")
    _graph_arg(units)
    _cell_arg(units)
    _config_dir_arg(units)
    units.set_defaults(func=_checked(_units))

    zenoh = what.add_parser("zenoh", help="the router's JSON5 configuration with access control")
    zenoh.add_argument("--out", required=True, help="directory to write router.json5 into")
    zenoh.add_argument(
        "--listen", action="append", help=f"endpoint to listen on (default {DEFAULT_LISTEN})"
    )
    zenoh.add_argument("--tls", action="store_true", help="mutual TLS with the cell CA")
    zenoh.add_argument(
        "--subjects",
        choices=("usernames", "cert_common_names"),
        default="usernames",
        help="match users by Zenoh username (default) or by certificate CN (needs --tls)",
    )
    zenoh.add_argument(
        "--two-hosts",
        choices=HOSTS,
        help="a cell on two hosts: the router of this host (see deploy/zenoh/README.md)",
    )
    zenoh.add_argument("--link", help="--two-hosts: the cell PC's endpoint for the link")
    zenoh.add_argument(
        "--link-interface", help="--two-hosts robot: the network interface towards the cell PC"
    )
    _robot_side_arg(zenoh)
    _graph_arg(zenoh)
    _cell_arg(zenoh)
    _config_dir_arg(zenoh)
    zenoh.set_defaults(func=_checked(_zenoh))

    cred = what.add_parser("credentials", help="fresh Zenoh passwords for every user")
    cred.add_argument("--out", required=True, help="directory for the (0600) files")
    cred.add_argument(
        "--two-hosts", action="store_true", help="a folder per host of a cell on two hosts"
    )
    _robot_side_arg(cred)
    _graph_arg(cred)
    cred.set_defaults(func=_checked(_credentials))

    certs = what.add_parser("certs", help="a cell CA and TLS certificates")
    certs.add_argument("--out", required=True, help="directory for the certificates and keys")
    certs.add_argument(
        "--host", action="append", help="router address or name (repeat; default 127.0.0.1)"
    )
    _graph_arg(certs)
    _cell_arg(certs)
    _config_dir_arg(certs)
    certs.set_defaults(func=_checked(_certs))

    router = sub.add_parser("router", help="run the cell's Zenoh router (auth, access control)")
    router.add_argument("--config", help="router JSON5 file (deploy/zenoh/router.json5)")
    router.add_argument("--listen", action="append", default=[], help="replace the endpoints")
    router.set_defaults(func=_router)
