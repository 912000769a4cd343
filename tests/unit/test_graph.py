"""Graph files (shared/deployment/service_table.py): the shipped ones, a bad field in one
line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from services.commands.packaged import HARDWARE_SIM_GRAPH, default_graph, graph_file
from shared.cell_config import load_cell
from shared.deployment.graph_env import graph_environment
from shared.deployment.service_table import Graph, load_graph, parse_graph
from shared.errors import ConfigError

SOURCE = Path("/srv/graphs/g.yaml")


def graph(services: dict[str, Any], **top: Any) -> Graph:
    """A graph parsed as if read from SOURCE."""
    return parse_graph({"name": "g", "cell_file": "cell.yaml", "services": services, **top}, SOURCE)


def refusal(services: dict[str, Any], **top: Any) -> str:
    """The one-line error a graph gets."""
    with pytest.raises(ConfigError) as caught:
        graph(services, **top)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"graph {SOURCE}: ")
    return message.removeprefix(f"graph {SOURCE}: ")


@pytest.mark.parametrize("name", ["sim.yaml", HARDWARE_SIM_GRAPH])
def test_the_shipped_graphs_load_with_their_cell_files_and_scenes(name: str) -> None:
    g = default_graph(name)
    assert g.source == graph_file(name).resolve()
    assert load_cell(g.cell_file).name == name.removesuffix(".yaml")
    assert g.scene is not None
    assert g.scene.is_file()
    assert g.simulated
    assert g.names[0] == "recorder"  # first up, last down: it records the whole run
    assert g.service("recorder").stop_timeout_s == 30.0
    assert g.router.endpoint == "tcp/127.0.0.1:7447"


def test_the_hardware_variant_puts_sim_devices_between_the_cell_and_the_gateways() -> None:
    sim, hw = default_graph(), default_graph(HARDWARE_SIM_GRAPH)
    assert [n for n in hw.names if n != "sim_devices"] == list(sim.names)
    assert hw.service("sim_devices").after == ("sim_cell",)
    for gateway in ("tactile_gateway", "robot_gateway"):
        assert sim.service(gateway).after == ("sim_cell",)
        assert hw.service(gateway).after == ("sim_devices",)


def test_defaults_and_relative_paths() -> None:
    g = graph({"a": None, "b": {"module": "elsewhere.b", "after": ["a"]}}, scene="s/x.yaml")
    assert g.service("a").module == "services.a"
    assert g.service("a").argv == ("-m", "services.a")
    assert g.service("b").module == "elsewhere.b"
    assert g.service("a").restart.limit == 3
    assert g.cell == "cell1"
    assert g.cell_file == Path("/srv/graphs/cell.yaml")
    assert g.scene == Path("/srv/graphs/s/x.yaml")
    assert not g.simulated


@pytest.mark.parametrize(
    ("services", "top", "expected"),
    [
        (
            {"a": {"restart": {"limit": -1}}},
            {},
            "services.a.restart.limit: Input should be greater than or equal to 0",
        ),
        ({"a": {"stop_timeout": 3}}, {}, "services.a.stop_timeout: Extra inputs are not permitted"),
        ({"a": None, "b": {"watchdog_s": 0}}, {}, "services.b.watchdog_s: Input should be greater"),
        ({"a": {"after": ["b"]}, "b": None}, {}, "services.a.after: b not a service above it"),
        ({"router": None}, {}, "services.router: the name is the router's"),
        ({"Bad Name": None}, {}, "services.Bad Name.name: service 'Bad Name': use lowercase"),
        (
            {"a": {"environment": {"CABLEROUTE_CELL_FILE": "x"}}},
            {},
            "services.a.environment: CABLEROUTE_CELL_FILE comes from the graph's cell_file",
        ),
        ({"a": None}, {"router": {"port": 1, "connect": "tcp/h:1"}}, "router: give port"),
        ({"a": None}, {"routr": {}}, "routr: Extra inputs are not permitted"),
        ({"a": None}, {"cell": "Cell 1"}, "cell: cell 'Cell 1': use lowercase"),
        ({}, {}, "services: Tuple should have at least 1 item"),
    ],
)
def test_a_bad_field_is_named(services: dict[str, Any], top: dict[str, Any], expected: str) -> None:
    assert refusal(services, **top).startswith(expected)


def test_a_service_that_is_not_a_mapping_is_named() -> None:
    assert refusal({"a": ["x"]}) == "services.a: a mapping"


def test_a_key_given_twice_is_refused_with_its_lines(tmp_path: Path) -> None:
    path = tmp_path / "g.yaml"
    path.write_text("name: g\ncell_file: c.yaml\nservices:\n  a: {}\n  a: {}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"duplicate key 'a' on line 5.*first given on line 4"):
        load_graph(path)


def test_only_keeps_the_order_and_trims_after() -> None:
    g = graph({"a": None, "b": {"after": ["a"]}, "c": {"after": ["a", "b"]}})
    cut = g.only(["c", "a"])
    assert cut.names == ("a", "c")
    assert cut.service("c").after == ("a",)
    with pytest.raises(KeyError, match="no service 'x'; known: a, b, c"):
        g.only(["x"])


def test_settings_become_one_file_with_a_section_per_service(
    tmp_path: Path, clean_env: None
) -> None:
    g = graph({"a": {"settings": {"rate_hz": 5.0}}, "b": None}, environment={"COMMON": "1"})
    env = graph_environment(g, tmp_path, tmp_path / "scene.yaml")
    assert env["COMMON"] == "1"
    assert env["CABLEROUTE_CELL_FILE"] == "/srv/graphs/cell.yaml"
    assert env["CABLEROUTE_GRAPH_FILE"] == str(SOURCE)
    assert env["CABLEROUTE_SCENE_FILE"] == str(tmp_path / "scene.yaml")
    written = Path(env["CABLEROUTE_SETTINGS_FILE"]).read_text(encoding="utf-8")
    assert written == "a:\n  rate_hz: 5.0\n"
    assert "CABLEROUTE_SETTINGS_FILE" not in graph_environment(graph({"b": None}), tmp_path, None)


def test_settings_in_the_graph_and_in_the_environment_are_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("CABLEROUTE_SETTINGS_FILE", "/etc/x.yaml")
    g = graph({"a": {"settings": {"rate_hz": 5.0}}})
    with pytest.raises(ConfigError, match="give the settings in one place"):
        graph_environment(g, tmp_path, None)


def test_an_optional_service_starts_only_when_asked_and_last() -> None:
    g = graph({"a": None, "b": {"after": ["a"]}}, optional={"v": {"after": ["a"]}})
    assert g.names == ("a", "b")
    assert g.service("v").after == ("a",)
    viewed = g.with_optional("v")
    assert viewed.names == ("a", "b", "v")
    assert viewed.optional == ()
    assert viewed.with_optional("v") == viewed
    assert g.only(["v", "a"]).names == ("a", "v")
    with pytest.raises(KeyError, match="no optional service 'x' in graph g"):
        g.with_optional("x")


def test_an_optional_service_is_checked_like_the_others() -> None:
    assert refusal({"a": None}, optional={"a": None}) == "optional.a: given twice"
    assert refusal({"a": None}, optional={"v": {"after": ["w"]}}) == (
        "optional.v.after: w not a service above it"
    )
    assert refusal({"a": None}, optional={"v": {"bogus": 1}}) == (
        "optional.v.bogus: Extra inputs are not permitted"
    )


def test_the_shipped_graphs_have_the_viewer_for_view() -> None:
    for name in ("sim.yaml", HARDWARE_SIM_GRAPH):
        g = default_graph(name)
        assert "viewer" not in g.names
        assert g.with_optional("viewer").names[-1] == "viewer"
