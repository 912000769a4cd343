"""The generated access control and credentials: derived from the topic table, nothing more."""

from __future__ import annotations

import argparse
import json
import stat
from pathlib import Path, PurePosixPath

import pytest
import zenoh

from services.commands import deploy
from services.commands.packaged import default_graph
from shared import keys
from shared.deployment.zenoh_acl import (
    EXTRA_PUBLISHERS,
    RouterTls,
    access_control,
    grants,
    render_router_json5,
    router_settings,
    users,
)
from shared.deployment.zenoh_credentials import (
    PASSWORD_ENV,
    USER_ENV,
    new_passwords,
    read_dictionary,
    write_credentials,
)
from shared.errors import ConfigError

REPO = Path(__file__).resolve().parents[2]
COMMITTED = REPO / "deploy" / "zenoh" / "router.json5"
DEFAULT_DICTIONARY = PurePosixPath("/etc/cableroute/zenoh/credentials.txt")


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    deploy.register(sub)
    args = parser.parse_args(argv)
    code: int = args.func(args)
    return code


def test_users_are_the_services_publishers_and_owners() -> None:
    names = users()
    assert len(names) == len(set(names))
    assert {s.name for s in default_graph().services} <= set(names)
    assert {t.publisher for t in keys.TOPICS} <= set(names)
    assert {q.owner for q in keys.QUERIES} <= set(names)
    assert keys.OPERATOR in names


def test_only_the_supervisor_may_command_motion_and_gripper() -> None:
    for topic in ("robot.cmd.motion", "robot.cmd.gripper"):
        key = keys.topic(topic).key("c1")
        allowed = [u for u in users() if key in grants("c1", u).put]
        assert allowed == [keys.ROUTING_SUPERVISOR]


def test_only_the_supervisor_may_keep_a_motion_going() -> None:
    key = keys.topic("routing.keepalive").key("c1")
    assert [u for u in users() if key in grants("c1", u).put] == [keys.ROUTING_SUPERVISOR]


def test_operator_and_supervisor_may_stop() -> None:
    key = keys.topic("robot.cmd.stop").key("c1")
    allowed = {u for u in users() if key in grants("c1", u).put}
    assert allowed == {keys.OPERATOR, keys.ROUTING_SUPERVISOR}


def test_every_put_grant_is_a_row_of_the_table() -> None:
    for user in users():
        for key in grants("c1", user).put:
            rows = [t for t in keys.TOPICS if t.key("c1") == key]
            assert len(rows) == 1, key
            row = rows[0]
            assert row.publisher == user or user in EXTRA_PUBLISHERS.get(row.name, ()), key


def test_every_topic_has_exactly_its_publishers() -> None:
    for spec in keys.TOPICS:
        key = spec.key("c1")
        allowed = {u for u in users() if key in grants("c1", u).put}
        assert allowed == {spec.publisher, *EXTRA_PUBLISHERS.get(spec.name, ())}, spec.name


def test_each_query_is_served_by_its_owner_only() -> None:
    for spec in keys.QUERIES:
        key = spec.key("c1")
        assert {u for u in users() if key in grants("c1", u).serve} == {spec.owner}


def test_policy_is_deny_by_default_and_never_allows_delete() -> None:
    acl = access_control("c1", users())
    assert acl["enabled"] is True
    assert acl["default_permission"] == "deny"
    for rule in acl["rules"]:
        assert rule["permission"] == "allow"
        assert "delete" not in rule["messages"]
        assert all(k.startswith("cableroute/c1/") for k in rule["key_exprs"])
        if "put" in rule["messages"] and "ingress" in rule["flows"]:
            assert "*" not in "".join(rule["key_exprs"]), rule["id"]
    rule_ids = {r["id"] for r in acl["rules"]}
    subject_ids = {s["id"] for s in acl["subjects"]}
    for policy in acl["policies"]:
        assert set(policy["rules"]) <= rule_ids
        assert set(policy["subjects"]) <= subject_ids


def test_zenoh_accepts_the_router_configuration() -> None:
    text = render_router_json5("c1", ["tcp/127.0.0.1:7447"], DEFAULT_DICTIONARY)
    conf = zenoh.Config.from_json5(text)
    assert json.loads(conf.get_json("access_control/default_permission")) == "deny"
    assert json.loads(conf.get_json("mode")) == "router"
    assert json.loads(conf.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False


def test_zenoh_rejects_a_misspelt_message_kind() -> None:
    settings = router_settings("c1", ["tcp/127.0.0.1:7447"], DEFAULT_DICTIONARY)
    settings["access_control"]["rules"][0]["messages"] = ["publish"]
    with pytest.raises(zenoh.ZError):
        zenoh.Config.from_json5(json.dumps(settings))


def test_rendered_file_is_the_settings_with_a_header() -> None:
    text = render_router_json5("c1", ["tcp/127.0.0.1:7447"], DEFAULT_DICTIONARY)
    assert text.startswith("// ")
    body = text[text.index("\n{") + 1 :]
    assert json.loads(body) == router_settings("c1", ["tcp/127.0.0.1:7447"], DEFAULT_DICTIONARY)


def test_committed_router_config_is_what_the_generator_renders() -> None:
    graph = default_graph()
    expected = render_router_json5(
        "cell1", ["tcp/127.0.0.1:7447"], DEFAULT_DICTIONARY, users(graph.names)
    )
    assert COMMITTED.read_text(encoding="utf-8") == expected, (
        "stale: run cableroute deploy zenoh --out deploy/zenoh"
    )


def test_credentials_are_private_and_round_trip(tmp_path: Path) -> None:
    passwords = new_passwords(users())
    assert len(set(passwords.values())) == len(passwords)
    dictionary = write_credentials(tmp_path / "cred", passwords)
    assert read_dictionary(dictionary) == passwords
    for path in (tmp_path / "cred").iterdir():
        assert stat.S_IMODE(path.stat().st_mode) == 0o600, path
    env = (tmp_path / "cred" / f"{keys.ROBOT_GATEWAY}.env").read_text(encoding="utf-8")
    assert env.splitlines() == [
        f"{USER_ENV}={keys.ROBOT_GATEWAY}",
        f"{PASSWORD_ENV}={passwords[keys.ROBOT_GATEWAY]}",
    ]


def test_a_broken_dictionary_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "credentials.txt"
    path.write_text("a:b\nno-colon\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"credentials.txt:2"):
        read_dictionary(path)


def test_deploy_credentials_and_zenoh_commands(tmp_path: Path) -> None:
    assert _cli(["deploy", "credentials", "--out", str(tmp_path / "c")]) == 0
    assert set(read_dictionary(tmp_path / "c" / "credentials.txt")) == set(users())
    assert _cli(["deploy", "zenoh", "--out", str(tmp_path / "z"), "--cell", "c2"]) == 0
    text = (tmp_path / "z" / "router.json5").read_text(encoding="utf-8")
    names = users(default_graph().names)
    assert text == render_router_json5("c2", ["tcp/127.0.0.1:7447"], DEFAULT_DICTIONARY, names)
    listen = ["--listen", "tcp/10.0.0.1:7447", "--listen", "tcp/127.0.0.1:7447"]
    assert _cli(["deploy", "zenoh", "--out", str(tmp_path / "z2"), *listen]) == 0
    conf = zenoh.Config.from_file(str(tmp_path / "z2" / "router.json5"))
    assert json.loads(conf.get_json("listen/endpoints")) == [
        "tcp/10.0.0.1:7447",
        "tcp/127.0.0.1:7447",
    ]


def test_tls_router_settings() -> None:
    tls = RouterTls(
        PurePosixPath("/t/ca.pem"), PurePosixPath("/t/r.pem"), PurePosixPath("/t/r.key")
    )
    settings = router_settings(
        "c1", ["tls/127.0.0.1:7447"], DEFAULT_DICTIONARY, tls=tls, subject="cert_common_names"
    )
    assert settings["transport"]["link"]["tls"] == {
        "root_ca_certificate": "/t/ca.pem",
        "listen_certificate": "/t/r.pem",
        "listen_private_key": "/t/r.key",
        "enable_mtls": True,
    }
    subjects = settings["access_control"]["subjects"]
    assert all(set(s) == {"id", "cert_common_names"} for s in subjects)
    zenoh.Config.from_json5(json.dumps(settings))
    with pytest.raises(ValueError, match="tls/ or quic/"):
        router_settings("c1", ["tcp/127.0.0.1:7447"], DEFAULT_DICTIONARY, tls=tls)
    with pytest.raises(ValueError, match="need TLS"):
        router_settings(
            "c1", ["tcp/127.0.0.1:7447"], DEFAULT_DICTIONARY, subject="cert_common_names"
        )
