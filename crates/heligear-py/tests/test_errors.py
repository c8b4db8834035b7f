"""Errors: the class hierarchy, and the CLI's messages word for word.

Each bad input is given to the CLI (a file or a `--set`) and to Python (the
same file, the same override, or the same table as a dict with the file's
name as source name); the messages must be equal.
"""

from __future__ import annotations

import errno
import os
import pickle
from pathlib import Path
from typing import Any, Callable

import pytest

import heligear
from conftest import BASELINE, Cli, csv_rows


def py_error(exc: type[BaseException], f: Callable[[], object]) -> BaseException:
    with pytest.raises(exc) as info:
        f()
    return info.value


def test_error_classes() -> None:
    assert issubclass(heligear.HeligearError, Exception)
    assert issubclass(heligear.ConfigError, heligear.HeligearError)
    assert issubclass(heligear.IntegrationError, heligear.HeligearError)
    assert not issubclass(heligear.ConfigError, heligear.IntegrationError)
    for cls in (heligear.HeligearError, heligear.ConfigError, heligear.IntegrationError):
        assert cls.__module__ == "heligear"
        assert cls.__doc__


# (dotted path, value for Config.set, text for the CLI's --set)
OVERRIDES: list[tuple[str, Any, str]] = [
    ("operating.speed_rpm", float("nan"), "nan"),
    ("operating.speed_rpm", float("inf"), "inf"),
    ("operating.speed_rpm", -3.0, "-3.0"),
    ("mesh.damping_ratio", 1.5, "1.5"),
    ("pinion.teeth", "many", "many"),
    ("pinion.teeth", 2.5, "2.5"),
    ("pinion.teeth", [25], "[25]"),
    ("solver.steps_per_mesh_period", "often", "often"),
    ("solver.steps_per_mesh_period", 5, "5"),
    ("solver.recorded_mesh_periods", 0, "0"),
    ("pitch_error.scale", -1, "-1"),
    ("sweep.pitch_error.scale", [], "[]"),
    ("sweep.pitch_error.scale", 3, "3"),
    ("sweep.operating.speed_rpm", [1500, float("nan")], "[1500, nan]"),
]


# What each CLI command does, in Python; `Config.validate` is the CLI's
# `sweep` up to running the cases.
COMMANDS: dict[str, Callable[[heligear.Config], object]] = {
    "params": heligear.params,
    "simulate": heligear.simulate,
    "sweep": heligear.sweep,
}


def check_like_the_cli(cli: Cli, path: Path | str, args: list[str], configs: list[heligear.Config]) -> int:
    """Each command refuses (with the CLI's message) or accepts every config
    as the CLI does with `path` and `args`; returns the number of refusals."""
    refused = 0
    for command, run in COMMANDS.items():
        expected = cli.outcome(command, Path(path), *args)
        for config in configs:
            runs = [lambda: run(config)]
            if command == "sweep":
                runs.append(config.validate)
            for f in runs:
                if expected is None:
                    f()
                else:
                    assert str(py_error(heligear.ConfigError, f)) == expected, command
        refused += expected is not None
    return refused


@pytest.mark.parametrize(("path", "value", "text"), OVERRIDES)
def test_invalid_values_raise_the_cli_message(cli: Cli, path: str, value: Any, text: str) -> None:
    as_value = heligear.load_config(BASELINE)
    as_value.set(path, value)
    # The same text through the CLI's own reading of --set values.
    as_text = heligear.load_config(BASELINE)
    as_text.set(path, text)
    assert check_like_the_cli(cli, BASELINE, ["--set", f"{path}={text}"], [as_value, as_text]) >= 1


def test_config_error_names_its_key(cli: Cli) -> None:
    config = heligear.load_config(BASELINE)
    config.set("mesh.damping_ratio", -0.2)
    e = py_error(heligear.ConfigError, config.validate)
    assert isinstance(e, heligear.ConfigError)
    assert e.key == "mesh.damping_ratio"
    assert "-0.2" in str(e)
    e = py_error(heligear.ConfigError, lambda: heligear.Config.from_toml("[pinion\n", "x.toml"))
    assert e.key is None


@pytest.mark.parametrize("path", ["operating..speed_rpm", "operating.speed_rpm.x", ".x"])
def test_malformed_paths_raise_the_cli_message(cli: Cli, path: str) -> None:
    expected = cli.error("params", str(BASELINE), "--set", f"{path}=3")
    config = heligear.load_config(BASELINE)
    assert str(py_error(heligear.ConfigError, lambda: config.set(path, 3))) == expected
    assert str(py_error(heligear.ConfigError, lambda: config.set(path, "3"))) == expected


def write(tmp_path: Path, name: str, data: bytes) -> Path:
    p = tmp_path / name
    p.write_bytes(data)
    return p


@pytest.mark.parametrize(
    ("name", "data"),
    [
        ("invalid.toml", b"[pinion\nteeth = 25\n"),
        ("empty.toml", b"# nothing\n"),
        ("latin1.toml", b'title = "Zahnr\xe4der"\n'),
        ("duplicate.toml", b"a = 1\na = 2\n"),
    ],
)
def test_unreadable_files_raise_the_cli_message(cli: Cli, tmp_path: Path, name: str, data: bytes) -> None:
    path = write(tmp_path, name, data)
    expected = cli.error("params", str(path))
    e = py_error(heligear.ConfigError, lambda: heligear.load_config(path))
    assert str(e) == expected
    if data.decode("utf-8", "replace") == data.decode("utf-8", "ignore"):
        text = data.decode()
        e = py_error(heligear.ConfigError, lambda: heligear.Config.from_toml(text, str(path)))
        assert str(e) == expected


def test_a_file_that_cannot_be_opened_raises_the_oserror_open_raises(cli: Cli, tmp_path: Path) -> None:
    path = tmp_path / "absent.toml"
    assert "No such file or directory" in cli.error("params", str(path))
    with pytest.raises(FileNotFoundError) as caught:
        heligear.load_config(path)
    e = caught.value
    assert isinstance(e, OSError) and e.errno == errno.ENOENT and e.filename == str(path)
    assert str(e) == f"[Errno 2] No such file or directory: '{path}'"
    with pytest.raises(IsADirectoryError):
        heligear.load_config(tmp_path)
    if os.geteuid() != 0:  # root opens any file
        locked = write(tmp_path, "locked.toml", b"")
        locked.chmod(0)
        with pytest.raises(PermissionError):
            heligear.load_config(locked)


@pytest.mark.parametrize(
    "path",
    ["operating.sped_rpm", "operatin.speed_rpm", "sweep.operating.sped_rpm", "mesh.dampng_ratio", "nonsense"],
)
def test_a_path_naming_no_key_is_refused_when_set(cli: Cli, path: str) -> None:
    expected = cli.error("params", str(BASELINE), "--set", f"{path}=3")
    assert "unknown key (expected" in expected
    config = heligear.load_config(BASELINE)
    before = config.copy()
    e = py_error(heligear.ConfigError, lambda: config.set(path, 3))
    assert str(e) == expected
    assert expected.startswith(f"{BASELINE}: {e.key}: unknown key")
    assert path.startswith(str(e.key).replace("sweep.", "", 1)) or path.startswith(str(e.key))
    assert config == before  # nothing was set
    config.set("operating.speed_rpm", 3)  # a known key with a value judged later


@pytest.mark.parametrize(
    "remove", ["operating.speed_rpm", "mesh.damping_ratio", "pinion", "bearings.damping_ratio"]
)
def test_missing_keys_raise_the_cli_message(cli: Cli, tmp_path: Path, remove: str) -> None:
    config = heligear.load_config(BASELINE)
    config.remove(remove)
    path = write(tmp_path, "missing.toml", config.to_toml().encode())
    as_file = heligear.load_config(path)
    as_dict = heligear.Config.from_dict(config.to_dict(), source_name=str(path))
    assert check_like_the_cli(cli, path, [], [as_file, as_dict]) == 3


def test_wrong_types_in_from_dict_raise_the_cli_message(cli: Cli, tmp_path: Path) -> None:
    d = heligear.load_config(BASELINE).to_dict()
    d["pinion"]["teeth"] = "25"
    d["gear"]["mass_kg"] = True
    path = tmp_path / "types.toml"
    config = heligear.Config.from_dict(d, source_name=str(path))
    path.write_text(config.to_toml())
    assert check_like_the_cli(cli, path, [], [config]) == 3


def test_integration_error_carries_the_cli_status(cli: Cli) -> None:
    # A divergence limit of 1 nm: the static deflection already exceeds it.
    csv_text = cli.summary("simulate", BASELINE, "--set", "solver.divergence_limit_mm=1e-6")
    status = csv_rows(csv_text)[1][1]
    assert status.startswith("diverged: ")
    config = heligear.load_config(BASELINE)
    config.set("solver.divergence_limit_mm", 1e-6)
    e = py_error(heligear.IntegrationError, lambda: heligear.simulate(config))
    assert isinstance(e, heligear.IntegrationError)
    assert str(e) == status
    assert e.time == 0.0
    assert e.case == "case-000"
    # A sweep does not raise: the case carries the status, as in summary.csv.
    sweep = heligear.sweep(config, {"pitch_error.scale": [0, 1]})
    assert sweep.status == [
        csv_rows(cli.summary("sweep", BASELINE, "--set", "solver.divergence_limit_mm=1e-6"))[k][1]
        for k in (1, 2)
    ]


def test_errors_pickle_with_their_attributes() -> None:
    config = heligear.load_config(BASELINE)
    config.set("mesh.damping_ratio", 2)
    e = py_error(heligear.ConfigError, config.validate)
    again = pickle.loads(pickle.dumps(e))
    assert type(again) is heligear.ConfigError
    assert str(again) == str(e)
    assert again.key == "mesh.damping_ratio"
    config = heligear.load_config(BASELINE)
    config.set("solver.divergence_limit_mm", 1e-6)
    e = py_error(heligear.IntegrationError, lambda: heligear.simulate(config))
    again = pickle.loads(pickle.dumps(e))
    assert type(again) is heligear.IntegrationError
    assert (str(again), again.time, again.case) == (str(e), 0.0, "case-000")


def test_inputs_where_the_model_means_little_warn_and_run(cli: Cli) -> None:
    config = heligear.load_config(BASELINE)
    config.set("operating.speed_rpm", 150000)
    config.set("geometry.helix_angle_deg", 0.26)
    p = cli.run("params", str(BASELINE), "--set", "operating.speed_rpm=150000", "--set", "geometry.helix_angle_deg=0.26")
    assert p.returncode == 0, p.stderr
    expected = [line[len("warning: ") :] for line in p.stderr.splitlines() if line.startswith("warning: ")]
    assert len(expected) == 2, p.stderr
    with pytest.warns(heligear.HeligearWarning) as caught:
        report = heligear.params(config)
    assert [str(w.message) for w in caught] == expected
    assert "did you give radians? 0.26 rad is 14.9 deg" in expected[1]
    assert "operating.speed_rpm: 150000 rpm" in expected[0]
    assert [w["key"] for w in report["warnings"]] == ["operating.speed_rpm", "geometry.helix_angle_deg"]
    assert issubclass(heligear.HeligearWarning, UserWarning)
