"""Configs: import, loading, round trips, overrides, pickling."""

from __future__ import annotations

import copy
import pickle

import pytest

import heligear
from conftest import BASELINE, Cli


def test_import_exposes_the_api() -> None:
    for name in heligear.__all__:
        assert hasattr(heligear, name), name
    assert heligear.CHANNELS == ("pinion_y", "gear_y", "pinion_z", "gear_z", "torsional")
    assert len(heligear.METRICS) == 56
    assert heligear.METRICS[25:27] == ("separation_fraction", "backside_fraction")
    assert heligear.METRICS[27:30] == ("kv_peak", "kv_rms", "kv_iso6336")
    assert heligear.METRICS[-1] == "gear_z_bearing_mesh3_n"
    assert heligear.__version__.count(".") == 2


def test_version_is_the_cli_version(cli: Cli) -> None:
    p = cli.run("--version")
    assert p.stdout.split() == ["heligear", heligear.__version__]


def test_load_config_names_the_path() -> None:
    config = heligear.load_config(BASELINE)
    assert config.source_name == str(BASELINE)
    assert heligear.load_config(str(BASELINE)) == config
    assert repr(config) == (
        f"Config(source_name='{BASELINE}', "
        "title='Baseline helical pair, geometric form: pitch-error scale study', "
        "form='geometric', speed_rpm=1500, pinion_torque_nm=200, "
        "sweep={'pitch_error.scale': [0, 1, 3, 5, 7, 9, 11]})"
    )
    assert config.validate() == 7  # the paper's seven pitch-error scales


def test_toml_round_trip_keeps_the_table() -> None:
    config = heligear.load_config(BASELINE)
    assert config.base_dir == BASELINE.parent
    again = heligear.Config.from_toml(config.to_toml(), str(BASELINE), base_dir=BASELINE.parent)
    assert again == config
    assert again.to_dict() == config.to_dict()
    # Equal configs also find their data files in the same folder.
    elsewhere = heligear.Config.from_toml(config.to_toml(), str(BASELINE))
    assert elsewhere.base_dir is None
    assert elsewhere != config
    assert elsewhere.to_dict() == config.to_dict()
    assert heligear.Config.from_toml(config.to_toml()).source_name == "<string>"


def test_dict_round_trip_keeps_the_table() -> None:
    config = heligear.load_config(BASELINE)
    d = config.to_dict()
    assert d["operating"]["speed_rpm"] == 1500
    assert d["sweep"]["pitch_error.scale"] == [0, 1, 3, 5, 7, 9, 11]
    again = heligear.Config.from_dict(d, source_name=str(BASELINE), base_dir=BASELINE.parent)
    assert again == config
    assert heligear.Config.from_dict(d).source_name == "<dict>"
    assert heligear.Config.from_dict(d).base_dir is None
    # to_dict is a copy.
    d["operating"]["speed_rpm"] = 1
    assert config.get("operating.speed_rpm") == 1500


def test_set_reads_text_as_the_cli_does() -> None:
    config = heligear.load_config(BASELINE)
    config.set("operating.speed_rpm", 3000)
    assert config.get("operating.speed_rpm") == 3000
    config.set("operating.speed_rpm", "3000.5")  # text is read as TOML, like --set
    assert config.get("operating.speed_rpm") == 3000.5
    config.set("solver.steps_per_mesh_period", "auto")  # not TOML: plain text
    assert config.get("solver.steps_per_mesh_period") == "auto"
    config.set("title", '"true"')
    assert config.get("title") == "true"
    config.set("geometry.normal_module_mm", "4")
    assert config.get("geometry.normal_module_mm") == 4
    config.set("sweep.operating.speed_rpm", [1000, 2500.5])
    assert config.get("sweep")["operating.speed_rpm"] == [1000, 2500.5]
    config.remove("sweep")
    with pytest.raises(KeyError):
        config.get("sweep")
    with pytest.raises(KeyError):
        config.remove("sweep")
    with pytest.raises(KeyError):
        config.get("no.such.key")


def test_set_changes_the_run_as_the_cli_set_does(cli: Cli) -> None:
    config = heligear.load_config(BASELINE)
    config.set("operating.speed_rpm", 3000)
    config.set("pitch_error.scale", 3)
    result = heligear.simulate(config)
    csv_text = cli.summary(
        "simulate",
        BASELINE,
        "--set",
        "operating.speed_rpm=3000",
        "--set",
        "pitch_error.scale=3",
    )
    assert result.summary_row == csv_text.splitlines()[1]


def test_numpy_values_convert_to_their_python_equivalents() -> None:
    np = pytest.importorskip("numpy")
    config = heligear.load_config(BASELINE)
    config.set("operating.speed_rpm", np.int64(2000))
    assert config.get("operating.speed_rpm") == 2000
    config.set("operating.pinion_torque_nm", np.float32(150.5))
    assert config.get("operating.pinion_torque_nm") == 150.5
    config.set("sweep.pitch_error.scale", np.array([0, 1, 3]))
    assert config.get("sweep") == {"pitch_error.scale": [0, 1, 3]}
    assert config.validate() == 3


def test_copies_are_independent() -> None:
    config = heligear.load_config(BASELINE)
    for other in (config.copy(), copy.copy(config), copy.deepcopy(config)):
        assert other == config
        other.set("operating.speed_rpm", 1)
        assert other != config
    assert config.get("operating.speed_rpm") == 1500


def test_config_pickles_as_its_toml_and_source() -> None:
    config = heligear.load_config(BASELINE)
    config.set("operating.speed_rpm", 2500)
    for protocol in range(pickle.HIGHEST_PROTOCOL + 1):
        again = pickle.loads(pickle.dumps(config, protocol=protocol))
        assert again == config
        assert again.source_name == config.source_name
        assert again.base_dir == config.base_dir
        assert again.get("operating.speed_rpm") == 2500


def test_configs_are_unhashable_since_they_change() -> None:
    with pytest.raises(TypeError):
        hash(heligear.load_config(BASELINE))
