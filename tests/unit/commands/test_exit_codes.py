"""The exit codes: one meaning each, listed in --help, errors mapped to them on one line; the
output files' folders; the shipped scenes found from any working directory."""

from __future__ import annotations

import errno
from pathlib import Path

import pytest

from services.cli import build_parser, run
from services.commands import exit_codes as codes
from services.commands.experiments import CONFIGURATIONS, load_scenes
from services.commands.outputs import output_file, output_folder, picture_file
from services.commands.packaged import scenarios_dir, scene_file
from services.recorder.drivers.mcap_read import RecordingError
from shared.deployment.launcher import LaunchError
from shared.errors import BusError, ConfigError, DriverError, RequestError, SceneError
from shared.messages import ErrorCode
from shared.runtime import EXIT_CONFIG, EXIT_FAILURE, EXIT_OK

REPO = Path(__file__).resolve().parents[3]


def test_every_code_is_distinct_and_listed_in_help(capsys: pytest.CaptureFixture[str]) -> None:
    values = [
        codes.EXIT_DONE,
        codes.EXIT_FAILED,
        codes.EXIT_BAD_INPUT,
        codes.EXIT_CANNOT_RUN,
        codes.EXIT_OUTPUT_CLOSED,
    ]
    assert values == [0, 1, 2, 3, 141]
    with pytest.raises(SystemExit) as done:
        build_parser().parse_args(["--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    listed = text[text.index("exit codes:") :]
    for value in values:
        assert f"\n  {value} " in listed
    assert f"exits {EXIT_CONFIG}, a bad setting, gives {codes.EXIT_BAD_INPUT}" in listed


@pytest.mark.parametrize(
    ("service_code", "expected"),
    [
        (EXIT_OK, codes.EXIT_DONE),
        (None, codes.EXIT_DONE),
        (EXIT_CONFIG, codes.EXIT_BAD_INPUT),
        (EXIT_FAILURE, codes.EXIT_CANNOT_RUN),
        (-9, codes.EXIT_CANNOT_RUN),
    ],
)
def test_a_services_exit_status_maps_to_ours(service_code: object, expected: int) -> None:
    assert codes.from_service(service_code) == expected


def test_a_service_main_run_in_process_gives_our_code() -> None:
    def bad_setting(argv: list[str]) -> None:
        raise SystemExit(EXIT_CONFIG)

    assert codes.run_service_main(bad_setting, []) == codes.EXIT_BAD_INPUT


@pytest.mark.parametrize(
    ("error", "expected"),
    [
        (ConfigError("x"), codes.EXIT_BAD_INPUT),
        (SceneError("x"), codes.EXIT_BAD_INPUT),
        (RecordingError("x"), codes.EXIT_BAD_INPUT),
        (FileNotFoundError(errno.ENOENT, "No such file or directory", "a.yaml"), 2),
        (BusError("x"), codes.EXIT_CANNOT_RUN),
        (RequestError(ErrorCode.BUSY, "x"), codes.EXIT_CANNOT_RUN),
        (DriverError("x"), codes.EXIT_CANNOT_RUN),
        (TimeoutError("x"), codes.EXIT_CANNOT_RUN),
        (LaunchError("sim_cell exited with code 1"), codes.EXIT_CANNOT_RUN),
        (LaunchError("sim_cell exited with code 78", EXIT_CONFIG), codes.EXIT_BAD_INPUT),
    ],
)
def test_errors_map_to_codes(error: BaseException, expected: int) -> None:
    assert codes.code_for(error) == expected


def test_a_list_of_problems_is_one_line() -> None:
    error = SceneError("s.yaml: invalid scene\nclips[0].radius_m: bad\ncable: worse")
    assert codes.one_line(error) == "s.yaml: invalid scene: clips[0].radius_m: bad; cable: worse"
    missing = FileNotFoundError(errno.ENOENT, "No such file or directory", "a.yaml")
    assert codes.one_line(missing) == "a.yaml: No such file or directory"


def test_an_expected_error_past_a_command_is_one_line_and_its_code(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "a-folder.json"
    folder.mkdir()
    scene = str(REPO / "deploy" / "scenarios" / "default.yaml")
    assert run(["shape", scene, "--json", str(folder)]) == codes.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err == f"cableroute shape: {folder}: is a folder; give a file name\n"


def test_output_folders_are_made(tmp_path: Path) -> None:
    assert output_file(tmp_path / "a" / "b" / "c.json").parent.is_dir()
    assert output_folder(tmp_path / "d" / "e").is_dir()
    assert picture_file(tmp_path / "f" / "g.png").parent.is_dir()


def test_a_folder_that_cannot_be_made_says_which(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ConfigError, match="cannot create the folder"):
        output_file(blocker / "x.json")


def test_a_picture_format_matplotlib_cannot_write_is_refused_early(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"cannot draw a \.xyz picture; use one of .*png"):
        picture_file(tmp_path / "route.xyz")
    assert picture_file(tmp_path / "route") == tmp_path / "route.png"  # as savefig names it


def test_the_shipped_scenes_are_the_repository_scenes() -> None:
    shipped = sorted(p.name for p in scenarios_dir().glob("*.yaml"))
    assert shipped == sorted(p.name for p in (REPO / "deploy" / "scenarios").glob("*.yaml"))
    assert (
        scene_file("default.yaml").read_bytes()
        == (REPO / "deploy" / "scenarios" / "default.yaml").read_bytes()
    )


def test_defaults_find_the_scenes_from_another_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    scenes = load_scenes(None)
    assert set(scenes) == set(CONFIGURATIONS)
    assert scene_file("default.yaml").is_file()
    args = build_parser().parse_args(["experiments"])
    assert args.scenarios is None  # None: the shipped scenes, wherever we run


def test_suite_refuses_a_missing_folder_and_a_bad_scene_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert run(["suite", str(tmp_path / "none")]) == codes.EXIT_BAD_INPUT
    assert (
        capsys.readouterr().err
        == f"cableroute suite: suite folder not found: {tmp_path / 'none'}\n"
    )
    (tmp_path / "a.yaml").write_text("name: a\nname: b\n")
    assert run(["suite", str(tmp_path), "--out", str(tmp_path / "out")]) == codes.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "duplicate key 'name' on line 2" in err
