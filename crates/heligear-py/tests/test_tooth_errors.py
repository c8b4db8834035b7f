"""Per-tooth pitch deviations from Python: lists and numpy arrays, CSV files
found beside the config, the shaft-order columns, the tooth pairs' contact
shares, refusals that name the key, and pickling.

Runs are kept short: 128 steps per mesh period (the step guard wants 93), a transient and a record of
200 mesh periods each (one hunting-tooth cycle lcm(25, 40) = 200 of the
baseline pair, so the core's rounding to whole cycles keeps them).
"""

from __future__ import annotations

import csv
import json
import math
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import heligear
from conftest import BASELINE, ROOT, Cli, csv_rows

MEASURED = ROOT / "configs" / "measured-pitch.toml"
FAST = {"steps_per_mesh_period": 128, "transient_mesh_periods": 200, "recorded_mesh_periods": 200}
FAST_SET = [f"solver.{k}={v}" for k, v in FAST.items()]
HUNTING = math.lcm(25, 40)

# Single pitch deviations of the 25 pinion teeth, um (0.1 um steps, summing to zero).
PINION_SINGLE_UM = [
    1.1, 0.5, -1.2, 1.0, 1.2, -2.2, -1.6, 0.3, 0.9, 1.4, -0.4, -0.8, 0.6,
    -1.1, 0.2, 1.3, -0.5, -0.9, 0.7, 0.4, -1.0, 0.8, -0.3, 0.1, -0.6,
]  # fmt: skip
# Cumulative deviations of the 40 gear teeth, whole um (for an integer array).
GEAR_CUMULATIVE_UM = [int(round(3 * math.sin(2 * math.pi * k / 40) + math.cos(6 * math.pi * k / 40))) for k in range(40)]


def fast_config(config: heligear.Config) -> heligear.Config:
    for k, v in FAST.items():
        config.set(f"solver.{k}", v)
    return config


def baseline_dict(**pitch_error: Any) -> dict[str, Any]:
    """The baseline pair as a dict, one case, short runs, no sinusoidal
    pitch error (the paper's perfect gears), with `pitch_error` keys added."""
    d = heligear.load_config(BASELINE).to_dict()
    del d["sweep"]
    d["solver"].update(FAST)
    pe = d["pitch_error"]
    del pe["accuracy_class"], pe["tolerance_of"]
    pe.update(pitch_error)
    return d


@pytest.fixture(scope="module")
def perfect() -> heligear.Result:
    return heligear.simulate(heligear.Config.from_dict(baseline_dict()))


@pytest.fixture(scope="module")
def per_tooth() -> heligear.Result:
    d = baseline_dict(pinion_single_pitch_um=PINION_SINGLE_UM, gear_cumulative_pitch_um=GEAR_CUMULATIVE_UM)
    return heligear.simulate(heligear.Config.from_dict(d))


def test_the_shaft_metrics_follow_the_base_metrics() -> None:
    assert len(heligear.METRICS) == 56
    assert len(heligear.SHAFT_METRICS) == 41
    assert heligear.SHAFT_METRICS[:8] == tuple(
        f"pinion_y_{m}_g"
        for m in (
            "pinion1",
            "pinion2",
            "gear1",
            "gear2",
            "mesh1_minus_pinion1",
            "mesh1_plus_pinion1",
            "mesh1_minus_gear1",
            "mesh1_plus_gear1",
        )
    )
    assert "torsional_pinion1_g" in heligear.SHAFT_METRICS
    assert heligear.SHAFT_METRICS[-1] == "min_pair_contact_fraction"
    assert not set(heligear.METRICS) & set(heligear.SHAFT_METRICS)


def test_a_result_without_tooth_errors_has_no_shaft_block(perfect: heligear.Result) -> None:
    assert perfect.shaft_teeth is None
    assert perfect.period_mesh_periods == 1
    fractions = perfect.pair_contact_fractions
    assert isinstance(fractions, np.ndarray) and fractions.dtype == np.float64
    assert fractions.shape == (0,)
    assert list(perfect.summary)[2:] == list(heligear.METRICS)
    assert "pinion1" not in perfect.amplitudes("torsional")
    assert perfect.poincare.shape == (200, 10)


def test_a_result_with_tooth_errors_has_the_shaft_block(per_tooth: heligear.Result) -> None:
    r = per_tooth
    assert r.summary["status"] == "ok"
    assert r.shaft_teeth == (25, 40)
    assert r.period_mesh_periods == HUNTING
    assert (r.recorded_mesh_periods, r.steps_per_mesh_period) == (200, 128)
    # One Poincaré point per hunting-tooth cycle.
    assert r.poincare.shape == (1, 10)
    assert list(r.summary)[2:] == [*heligear.METRICS, *heligear.SHAFT_METRICS]
    fractions = r.pair_contact_fractions
    assert fractions.dtype == np.float64 and fractions.shape == (HUNTING,)
    assert not fractions.flags.writeable
    assert ((fractions >= 0) & (fractions <= 1)).all()
    assert r.summary["min_pair_contact_fraction"] == fractions.min()
    amp = r.amplitudes("torsional")
    assert list(amp) == [
        "mean",
        "rms",
        "peak",
        "mesh1",
        "mesh2",
        "mesh3",
        "pinion1",
        "pinion2",
        "gear1",
        "gear2",
        "mesh1_minus_pinion1",
        "mesh1_plus_pinion1",
        "mesh1_minus_gear1",
        "mesh1_plus_gear1",
    ]
    for name in ("pinion1", "gear1", "mesh1_plus_gear1"):
        assert amp[name] / 9.80665 == r.summary[f"torsional_{name}_g"]
    # The deviations excite the shaft orders.
    assert amp["pinion1"] > 0 and amp["gear1"] > 0
    # The shaft orders lie on exact bins of the spectrum: the record is one
    # hunting cycle, so pinion order 1 is bin recorded / z_p.
    _, spectrum = r.spectrum("torsional")
    assert spectrum[r.recorded_mesh_periods // 25] == pytest.approx(amp["pinion1"], rel=1e-9)
    assert spectrum[r.recorded_mesh_periods // 40] == pytest.approx(amp["gear1"], rel=1e-9)


def test_lists_and_numpy_arrays_give_the_same_result(per_tooth: heligear.Result) -> None:
    as_arrays = baseline_dict(
        pinion_single_pitch_um=np.array(PINION_SINGLE_UM),
        gear_cumulative_pitch_um=np.array(GEAR_CUMULATIVE_UM),  # an integer array
    )
    assert np.array(GEAR_CUMULATIVE_UM).dtype.kind == "i"
    config = heligear.Config.from_dict(as_arrays)
    assert config.get("pitch_error.pinion_single_pitch_um") == PINION_SINGLE_UM
    assert config.get("pitch_error.gear_cumulative_pitch_um") == GEAR_CUMULATIVE_UM
    r = heligear.simulate(config)
    assert r.summary_row == per_tooth.summary_row
    assert np.array_equal(r.acceleration["torsional"], per_tooth.acceleration["torsional"])
    assert np.array_equal(r.pair_contact_fractions, per_tooth.pair_contact_fractions)
    # Config.set takes arrays too, of any float width.
    other = heligear.Config.from_dict(baseline_dict())
    other.set("pitch_error.pinion_single_pitch_um", np.array(PINION_SINGLE_UM, dtype=np.float64))
    other.set("pitch_error.gear_cumulative_pitch_um", np.array(GEAR_CUMULATIVE_UM, dtype=np.float32))
    # Float arrays give floats, so the tables differ (1.0 is not 1 in TOML)
    # while the deviations, and so the results, are the same.
    assert other.get("pitch_error.gear_cumulative_pitch_um") == [float(v) for v in GEAR_CUMULATIVE_UM]
    assert heligear.simulate(other).summary_row == per_tooth.summary_row


def test_the_cli_gives_the_same_row(cli: Cli, per_tooth: heligear.Result) -> None:
    # The CLI cannot remove the baseline's sinusoid with --set: give it the
    # dict's table as a file, and the deviations as overrides.
    path = cli.scratch / "no-sinusoid.toml"
    path.write_text(heligear.Config.from_dict(baseline_dict()).to_toml())
    pinion = ", ".join(map(str, PINION_SINGLE_UM))
    gear = ", ".join(map(str, GEAR_CUMULATIVE_UM))
    text = cli.summary(
        "simulate",
        path,
        "--set",
        f"pitch_error.pinion_single_pitch_um=[{pinion}]",
        "--set",
        f"pitch_error.gear_cumulative_pitch_um=[{gear}]",
    )
    header, row = csv_rows(text)
    assert header == list(per_tooth.summary)
    assert per_tooth.summary_row.split(",") == row


def test_equal_deviations_only_shift_the_static_equilibrium(perfect: heligear.Result) -> None:
    # The same cumulative deviation on every tooth of both members moves
    # every pair's error by one constant: the static equilibrium shifts, the
    # dynamics about it stay those of perfect gears.
    d = baseline_dict(pinion_cumulative_pitch_um=[4.0] * 25, gear_cumulative_pitch_um=np.full(40, -1.5))
    shifted = heligear.simulate(heligear.Config.from_dict(d))
    assert shifted.shaft_teeth == (25, 40)
    assert shifted.recorded_mesh_periods == perfect.recorded_mesh_periods
    for c in heligear.CHANNELS:
        name = f"{c}_rms_g"
        a, b = shifted.summary[name], perfect.summary[name]
        assert isinstance(a, float) and isinstance(b, float)
        assert a == pytest.approx(b, rel=1e-9), name
    # Nothing varies from tooth to tooth, so nothing at the shaft orders.
    torsional_rms = perfect.summary["torsional_rms_g"]
    assert isinstance(torsional_rms, float)
    for name in ("pinion1", "gear1", "mesh1_minus_pinion1"):
        value = shifted.summary[f"torsional_{name}_g"]
        assert isinstance(value, float)
        assert value <= 1e-9 * torsional_rms, name
    # Equal single deviations close to none at all.
    closed = heligear.simulate(heligear.Config.from_dict(baseline_dict(pinion_single_pitch_um=[0.7] * 25)))
    assert closed.summary["torsional_rms_g"] == pytest.approx(torsional_rms, rel=1e-9)


@pytest.fixture(scope="module")
def measured() -> heligear.Sweep:
    config = fast_config(heligear.load_config(MEASURED))
    return heligear.sweep(config, {"pitch_error.scale": [0.5, 1]}, jobs=2, keep_results=True)


def test_a_config_loaded_from_its_path_finds_its_csv_files(measured: heligear.Sweep) -> None:
    config = heligear.load_config(MEASURED)
    assert config.base_dir == MEASURED.parent
    assert measured.status == ["ok", "ok"]
    assert measured.header == ["case", "status", "pitch_error.scale", *heligear.METRICS, *heligear.SHAFT_METRICS]
    columns = measured.to_numpy()
    assert list(columns) == measured.header[2:]
    for name in heligear.SHAFT_METRICS:
        assert columns[name].dtype == np.float64 and columns[name].shape == (2,)
        assert np.isfinite(columns[name]).all(), name
    assert (measured["torsional_pinion1_g"] > 0).all()
    contact = measured["min_pair_contact_fraction"]
    assert ((contact >= 0) & (contact <= 1)).all()
    for k, r in enumerate(measured.results):
        assert r is not None
        assert r.shaft_teeth == (25, 40)
        fractions = r.pair_contact_fractions
        assert fractions.shape == (HUNTING,)
        assert ((fractions >= 0) & (fractions <= 1)).all()
        assert fractions.min() == contact[k]
        assert r.summary_row == measured.rows[k]
    summary = measured.summary[1]
    assert summary["pitch_error.scale"] == 1
    assert summary["torsional_gear1_g"] == measured["torsional_gear1_g"][1]


def test_the_measured_sweep_equals_the_cli(cli: Cli, measured: heligear.Sweep) -> None:
    args: list[str] = []
    for a in [*FAST_SET, "sweep.pitch_error.scale=[0.5, 1]"]:
        args += ["--set", a]
    assert measured.to_csv() == cli.summary("sweep", MEASURED, "-j", "2", *args)


def test_relative_file_names_of_text_and_dicts(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    text = MEASURED.read_text()
    monkeypatch.chdir(tmp_path)
    # From text or a dict: relative names are found in the working directory
    # at the time the config is used (none here)...
    lost = fast_config(heligear.Config.from_toml(text, "measured.toml"))
    assert lost.base_dir is None
    with pytest.raises(heligear.ConfigError) as info:
        lost.validate()
    assert info.value.key == "pitch_error.pinion_single_pitch_file"
    assert "measured-pitch-pinion.csv" in str(info.value)
    # ... or in base_dir.
    found = fast_config(heligear.Config.from_toml(text, "measured.toml", base_dir=MEASURED.parent))
    assert found.base_dir == MEASURED.parent
    as_dict = heligear.Config.from_dict(found.to_dict(), "measured.toml", base_dir=str(MEASURED.parent))
    assert as_dict == found
    expected = heligear.simulate(found).summary_row
    assert heligear.simulate(as_dict).summary_row == expected
    monkeypatch.chdir(MEASURED.parent)
    assert heligear.simulate(lost).summary_row == expected


def test_pickled_configs_keep_their_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    config = fast_config(heligear.load_config(MEASURED))
    again = pickle.loads(pickle.dumps(config))
    assert again == config
    assert again.base_dir == MEASURED.parent
    assert again.copy().base_dir == MEASURED.parent
    monkeypatch.chdir(tmp_path)
    assert again.validate() == 1
    # Pickles of earlier versions: text and source name only, then with the
    # base folder but not the confinement.
    fn, (text, source, base_dir, confined) = config.__reduce__()
    assert confined is False
    old = fn(text, source)
    assert old.base_dir is None
    assert old.to_toml() == config.to_toml()
    older = fn(text, source, base_dir)
    assert older.base_dir == MEASURED.parent
    assert not older.is_confined


def test_a_wrong_tooth_count_names_the_key(cli: Cli) -> None:
    config = heligear.load_config(BASELINE)
    config.set("pitch_error.pinion_single_pitch_um", np.zeros(24))
    with pytest.raises(heligear.ConfigError) as info:
        heligear.simulate(config)
    e = info.value
    assert e.key == "pitch_error.pinion_single_pitch_um"
    assert "expected one value per tooth: the pinion has 25 teeth" in str(e)
    assert str(e).endswith("got 24 values")
    expected = cli.error("simulate", str(BASELINE), "--set", f"pitch_error.pinion_single_pitch_um=[{', '.join(['0.0'] * 24)}]")
    assert str(e) == expected
    gear = heligear.Config.from_dict(baseline_dict(gear_cumulative_pitch_um=[1.0] * 41))
    with pytest.raises(heligear.ConfigError, match="the gear has 40 teeth") as info:
        gear.validate()
    assert info.value.key == "pitch_error.gear_cumulative_pitch_um"


def test_arrays_of_more_dimensions_are_refused_by_key() -> None:
    d = baseline_dict(pinion_single_pitch_um=np.zeros((5, 5)))
    with pytest.raises(heligear.ConfigError) as info:
        heligear.Config.from_dict(d)
    assert info.value.key == "pitch_error.pinion_single_pitch_um"
    assert str(info.value) == (
        "<dict>: pitch_error.pinion_single_pitch_um: expected a 1-D numpy array (a list of values, "
        "such as one per tooth), not a 2-D one, got a numpy array of shape (5, 5)"
    )
    config = heligear.load_config(BASELINE)
    with pytest.raises(heligear.ConfigError) as info:
        config.set("pitch_error.gear_single_pitch_um", np.zeros((1, 40)))
    assert info.value.key == "pitch_error.gear_single_pitch_um"
    # Under [sweep] a 2-D array is one row per case, no more.
    with pytest.raises(heligear.ConfigError, match="not a 3-D one") as info:
        heligear.sweep(config, {"pitch_error.pinion_single_pitch_um": np.zeros((2, 1, 25))})
    assert info.value.key == "sweep.pitch_error.pinion_single_pitch_um"


def test_non_finite_deviations_reach_the_core_check() -> None:
    values = np.array(PINION_SINGLE_UM)
    values[2] = np.nan
    config = heligear.Config.from_dict(baseline_dict(pinion_single_pitch_um=values))
    with pytest.raises(heligear.ConfigError) as info:
        config.validate()
    key = info.value.key
    assert key is not None and key.startswith("pitch_error.pinion_single_pitch_um")
    assert "tooth 3" in key


def test_rows_of_a_2d_array_sweep_per_tooth_deviations(per_tooth: heligear.Result) -> None:
    config = heligear.Config.from_dict(baseline_dict(gear_cumulative_pitch_um=GEAR_CUMULATIVE_UM))
    rows = np.array([np.zeros(25), PINION_SINGLE_UM])
    s = heligear.sweep(config, {"pitch_error.pinion_single_pitch_um": rows}, jobs=2)
    assert s.status == ["ok", "ok"]
    assert "min_pair_contact_fraction" in s.columns
    # The swept list is one quoted CSV field.
    row = next(csv.reader([s.rows[1]]))
    assert json.loads(row[2]) == PINION_SINGLE_UM
    assert row[3:] == per_tooth.summary_row.split(",")[2:]


def test_results_and_sweeps_with_tooth_errors_pickle(per_tooth: heligear.Result, measured: heligear.Sweep) -> None:
    again = pickle.loads(pickle.dumps(per_tooth))
    assert again.summary_row == per_tooth.summary_row
    assert again.summary == per_tooth.summary
    assert again.shaft_teeth == (25, 40)
    assert again.period_mesh_periods == HUNTING
    assert np.array_equal(again.pair_contact_fractions, per_tooth.pair_contact_fractions)
    assert not again.pair_contact_fractions.flags.writeable
    for c in heligear.CHANNELS:
        assert again.amplitudes(c) == per_tooth.amplitudes(c)
    assert repr(again) == repr(per_tooth)
    s = pickle.loads(pickle.dumps(measured))
    assert s.to_csv() == measured.to_csv()
    assert list(s.columns) == list(measured.columns)
    assert np.array_equal(s["torsional_pinion1_g"], measured["torsional_pinion1_g"])
    r = s.results[1]
    assert r is not None
    assert np.array_equal(r.pair_contact_fractions, measured.results[1].pair_contact_fractions)  # type: ignore[union-attr]


def test_states_without_the_tooth_error_items_still_load(perfect: heligear.Result, per_tooth: heligear.Result) -> None:
    # A state of an earlier version has none of the per-tooth items.
    fn, (state,) = perfect.__reduce__()
    old = {k: v for k, v in state.items() if k not in ("shaft_teeth", "pair_contact_fractions", "shaft_amplitudes", "period_mesh_periods")}
    r = fn(old)
    assert r.summary_row == perfect.summary_row
    assert r.shaft_teeth is None
    assert r.pair_contact_fractions.shape == (0,)
    assert r.period_mesh_periods == 1
    assert r.amplitudes("torsional") == perfect.amplitudes("torsional")
    # A shaft block without its tooth counts is no state.
    fn, (state,) = per_tooth.__reduce__()
    for key in ("shaft_teeth", "shaft_amplitudes"):
        forged = dict(state)
        del forged[key]
        with pytest.raises(ValueError, match="not a heligear state"):
            fn(forged)


def test_a_confined_config_reads_no_file_outside_its_folder(tmp_path: Path) -> None:
    # Issue 32 D25: a config a worker did not write names a system file.
    # Anywhere (local use) it is read and its fault quotes the line; a
    # confined config (what heligear.distributed workers run) refuses it
    # unread, and faults in its own folder's files quote nothing of them.
    secret = tmp_path / "outside" / "secret.csv"
    secret.parent.mkdir()
    secret.write_text("tooth,deviation_um\n1,hunter2\n")
    folder = tmp_path / "configs"
    folder.mkdir()
    (folder / "own.csv").write_text("tooth,deviation_um\n1,swordfish\n")
    (folder / "link.csv").symlink_to(secret)
    text = MEASURED.read_text()
    key = "pitch_error.pinion_single_pitch_file"
    for name in [str(secret), "../outside/secret.csv", "link.csv"]:
        config = fast_config(heligear.Config.from_toml(text, "measured.toml", base_dir=folder))
        config.set(key, name)
        with pytest.raises(heligear.ConfigError) as info:
            config.validate()
        assert "hunter2" in str(info.value), name
        confined = config.confined()
        assert confined.is_confined and not config.is_confined
        with pytest.raises(heligear.ConfigError) as info:
            confined.validate()
        assert info.value.key == key
        assert "hunter2" not in str(info.value)
        assert "confined to the config's folder" in str(info.value), str(info.value)
        # A pickled confined config stays confined.
        again = pickle.loads(pickle.dumps(confined))
        assert again.is_confined and again == confined
    config = fast_config(heligear.Config.from_toml(text, "measured.toml", base_dir=folder)).confined()
    config.set(key, "own.csv")
    with pytest.raises(heligear.ConfigError) as info:
        config.validate()
    assert "swordfish" not in str(info.value)
    assert "line 2, column 2: not a finite number" in str(info.value), str(info.value)
    # A confined config without a folder names no data file.
    bare = fast_config(heligear.Config.from_toml(text, "measured.toml")).confined()
    with pytest.raises(heligear.ConfigError, match="has none"):
        bare.validate()
    # The config's own files, beside it, are read as before.
    beside = fast_config(heligear.load_config(MEASURED)).confined()
    assert beside.validate() >= 1
