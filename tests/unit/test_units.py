"""The systemd units: rendered from a graph file, every value traced to its service."""

from __future__ import annotations

import argparse
from pathlib import Path, PurePosixPath

import pytest

from services.commands import deploy
from services.commands.exit_codes import EXIT_BAD_INPUT
from services.commands.packaged import default_graph
from shared.deployment.service_table import Graph, ServiceSpec, parse_graph
from shared.deployment.systemd_units import (
    HARDENING,
    TARGET,
    InstallLayout,
    render_units,
    unit_name,
)

GRAPH = default_graph()
ROUTER = GRAPH.router.as_service()

REPO = Path(__file__).resolve().parents[2]
COMMITTED = REPO / "deploy" / "systemd"


def parse_unit(text: str) -> dict[str, dict[str, list[str]]]:
    """Sections → key → every value (systemd keys may repeat)."""
    sections: dict[str, dict[str, list[str]]] = {}
    current: dict[str, list[str]] | None = None
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("[") and line.endswith("]"):
            current = sections.setdefault(line[1:-1], {})
            continue
        assert current is not None, f"a key before any section: {line!r}"
        key, sep, value = line.partition("=")
        assert sep, f"not key=value: {line!r}"
        current.setdefault(key, []).append(value)
    return sections


def one(unit: dict[str, dict[str, list[str]]], section: str, key: str) -> str:
    values = unit[section][key]
    assert len(values) == 1, (section, key, values)
    return values[0]


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    deploy.register(sub)
    args = parser.parse_args(argv)
    code: int = args.func(args)
    return code


@pytest.fixture
def units() -> dict[str, dict[str, dict[str, list[str]]]]:
    return {name: parse_unit(text) for name, text in render_units(InstallLayout(), GRAPH).items()}


def test_one_unit_per_service_plus_router_and_target(units: dict[str, object]) -> None:
    expected = {TARGET, unit_name(ROUTER.name), *(unit_name(s.name) for s in GRAPH.services)}
    assert set(units) == expected


@pytest.mark.parametrize("spec", [*GRAPH.services, ROUTER], ids=lambda s: s.name)
def test_values_come_from_the_table(
    units: dict[str, dict[str, dict[str, list[str]]]], spec: ServiceSpec
) -> None:
    unit = units[unit_name(spec.name)]
    assert one(unit, "Service", "Type") == "notify"
    assert one(unit, "Service", "WatchdogSec") == f"{spec.watchdog_s:g}s"
    assert one(unit, "Service", "TimeoutStopSec") == f"{spec.stop_timeout_s:g}s"
    assert one(unit, "Service", "Restart") == "on-failure"
    assert one(unit, "Service", "RestartPreventExitStatus") == "78"
    assert one(unit, "Unit", "StartLimitBurst") == str(spec.restart.limit + 1)
    assert one(unit, "Unit", "StartLimitIntervalSec") == f"{spec.restart.window_s:g}s"
    exec_start = one(unit, "Service", "ExecStart").split()
    assert exec_start[:3] == ["/opt/cableroute/venv/bin/python", "-m", spec.module]
    assert one(unit, "Service", "StandardOutput") == "journal"
    assert one(unit, "Service", "StandardError") == "journal"
    assert one(unit, "Service", "SyslogIdentifier") == f"cableroute-{spec.name}"
    assert one(unit, "Service", "DynamicUser") == "yes"
    assert "CABLEROUTE_CELL=cell1" in unit["Service"]["Environment"]
    assert one(unit, "Unit", "PartOf") == TARGET
    assert one(unit, "Install", "WantedBy") == TARGET
    for key, value in HARDENING:
        assert one(unit, "Service", key) == value
    assert one(unit, "Service", "ProtectSystem") == "strict"
    assert one(unit, "Service", "StateDirectory") == f"cableroute/{spec.name}"


@pytest.mark.parametrize("spec", GRAPH.services, ids=lambda s: s.name)
def test_services_need_the_router_and_their_dependencies(
    units: dict[str, dict[str, dict[str, list[str]]]], spec: ServiceSpec
) -> None:
    unit = units[unit_name(spec.name)]
    wanted = {unit_name(ROUTER.name), *(unit_name(d) for d in spec.after)}
    assert set(one(unit, "Unit", "Requires").split()) == wanted
    assert wanted <= set(one(unit, "Unit", "After").split())
    env_files = unit["Service"]["EnvironmentFile"]
    assert env_files == [
        "-/etc/cableroute/cell.env",
        f"/etc/cableroute/credentials/{spec.name}.env",
    ]


def test_router_gets_its_config_and_its_credentials(
    units: dict[str, dict[str, dict[str, list[str]]]],
) -> None:
    unit = units[unit_name(ROUTER.name)]
    assert "Requires" not in unit["Unit"]
    exec_start = one(unit, "Service", "ExecStart").split()
    assert exec_start[-2:] == ["--config", "/etc/cableroute/zenoh/router.json5"]
    assert one(unit, "Service", "LoadCredential") == (
        "credentials.txt:/etc/cableroute/zenoh/credentials.txt"
    )
    assert "EnvironmentFile" not in unit["Service"]


def test_target_wants_everything(units: dict[str, dict[str, dict[str, list[str]]]]) -> None:
    target = units[TARGET]
    everything = [unit_name(s.name) for s in (ROUTER, *GRAPH.services)]
    assert one(target, "Unit", "Wants").split() == everything
    assert one(target, "Install", "WantedBy") == "multi-user.target"


def test_a_shared_user_replaces_dynamic_users() -> None:
    layout = InstallLayout(venv=PurePosixPath("/srv/venv"), user="cableroute", cell="lab-2")
    for name, text in render_units(layout, GRAPH).items():
        if name == TARGET:
            continue
        unit = parse_unit(text)
        assert one(unit, "Service", "User") == "cableroute"
        assert "DynamicUser" not in unit["Service"]
        assert "CABLEROUTE_CELL=lab-2" in unit["Service"]["Environment"]
        assert one(unit, "Service", "ExecStart").startswith("/srv/venv/bin/python -m ")
        assert "can read each other's environment" in text


def _graph(services: dict[str, object], **top: object) -> Graph:
    data = {"name": "g", "cell_file": "cell.yaml", "services": services, **top}
    return parse_graph(data, Path("/srv/graphs/g.yaml"))


def test_fractional_seconds_are_milliseconds() -> None:
    graph = _graph({"quick": {"watchdog_s": 2.5, "stop_timeout_s": 0.25}})
    unit = parse_unit(render_units(InstallLayout(), graph)[unit_name("quick")])
    assert one(unit, "Service", "WatchdogSec") == "2500ms"
    assert one(unit, "Service", "TimeoutStopSec") == "250ms"
    assert one(unit, "Service", "ExecStart").endswith(" -m services.quick")


def test_the_graphs_environment_settings_and_cell_file_reach_the_units() -> None:
    graph = _graph(
        {
            "a": {"environment": {"A_MODE": "two words", "A_PCT": "50%"}},
            "b": {"settings": {"rate_hz": 5.0}},
        },
        environment={"COMMON": "1"},
    )
    units = {n: parse_unit(t) for n, t in render_units(InstallLayout(), graph).items()}
    a, b = units[unit_name("a")]["Service"], units[unit_name("b")]["Service"]
    for env in (a["Environment"], b["Environment"]):
        assert "CABLEROUTE_CELL_FILE=/etc/cableroute/cells/cell.yaml" in env
        assert "CABLEROUTE_SETTINGS_FILE=/etc/cableroute/settings.yaml" in env
        assert "COMMON=1" in env
    assert '"A_MODE=two words"' in a["Environment"]
    assert '"A_PCT=50%%"' in a["Environment"]  # systemd reads %% as %
    assert not any(e.startswith("A_") for e in b["Environment"])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cell": "Bad Cell"}, "cell"),
        ({"user": "root; rm"}, "user"),
        ({"venv": PurePosixPath("relative/venv")}, "absolute"),
    ],
)
def test_bad_layouts_are_refused(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        InstallLayout(**kwargs)  # type: ignore[arg-type]


def test_committed_units_are_what_the_generator_renders() -> None:
    rendered = render_units(InstallLayout(), GRAPH)
    committed = {p.name: p.read_text(encoding="utf-8") for p in COMMITTED.glob("cableroute*")}
    assert set(committed) == set(rendered), "run: cableroute deploy units --prefix deploy/systemd"
    for name, text in rendered.items():
        assert committed[name] == text, (
            f"{name} is stale: cableroute deploy units --prefix deploy/systemd"
        )


def test_deploy_units_writes_and_removes_stale_units(tmp_path: Path) -> None:
    stale = tmp_path / "cableroute-retired.service"
    stale.write_text("[Unit]\n", encoding="utf-8")
    keep = tmp_path / "other.service"
    keep.write_text("[Unit]\n", encoding="utf-8")
    code = _cli(["deploy", "units", "--prefix", str(tmp_path), "--cell", "c9", "--user", "cr"])
    assert code == 0
    assert not stale.exists()
    assert keep.exists()
    layout = InstallLayout(user="cr", cell="c9")
    for name, text in render_units(layout, GRAPH).items():
        assert (tmp_path / name).read_text(encoding="utf-8") == text


def test_deploy_units_refuses_a_bad_cell(tmp_path: Path) -> None:
    assert _cli(["deploy", "units", "--prefix", str(tmp_path), "--cell", "B A D"]) == EXIT_BAD_INPUT


def test_tls_passes_each_unit_its_key_and_client_config() -> None:
    units = {n: parse_unit(t) for n, t in render_units(InstallLayout(tls=True), GRAPH).items()}
    router = units[unit_name(ROUTER.name)]["Service"]
    assert router["LoadCredential"] == [
        "credentials.txt:/etc/cableroute/zenoh/credentials.txt",
        "router.key:/etc/cableroute/tls/router.key",
    ]
    for spec in GRAPH.services:
        service = units[unit_name(spec.name)]["Service"]
        assert service["LoadCredential"] == [f"tls.key:/etc/cableroute/tls/{spec.name}.key"]
        config = f"CABLEROUTE_ZENOH_CONFIG_FILE=/etc/cableroute/tls/{spec.name}.json5"
        assert config in service["Environment"]
