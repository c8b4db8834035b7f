"""simulate: arrays, summary, spectra and parameters, against the CLI."""

from __future__ import annotations

import json
import pickle
from typing import Any

import numpy as np
import pytest

import heligear
from conftest import BASELINE, Cli, csv_rows


@pytest.fixture(scope="module")
def result() -> heligear.Result:
    return heligear.simulate(heligear.load_config(BASELINE))


def test_arrays_have_the_record_shape_and_float64(result: heligear.Result) -> None:
    # The baseline records 128 mesh periods of 256 steps.
    n = 128 * 256
    assert (result.recorded_mesh_periods, result.steps_per_mesh_period) == (128, 256)
    series = [
        result.time,
        result.mesh_force,
        result.contact_force,
        result.dynamic_transmission_error,
        *result.bearing_forces.values(),
        result.mesh_deflection,
        result.transmission_error,
        result.pinion_angular_acceleration,
        result.gear_angular_acceleration,
        *result.acceleration.values(),
    ]
    for a in series:
        assert isinstance(a, np.ndarray)
        assert a.dtype == np.float64
        assert a.shape == (n,)
        assert not a.flags.writeable
        assert np.isfinite(a).all()
    assert list(result.acceleration) == list(heligear.CHANNELS)
    assert result.poincare.shape == (128, 10)
    assert result.final_state.shape == (10,)
    # Samples one RK4 step apart: mesh period / 256, at 625 Hz mesh frequency.
    assert result.mesh_frequency_hz == pytest.approx(625.0)
    assert np.diff(result.time) == pytest.approx(1 / 625 / 256)
    # Arrays are shared, not copied, on access.
    assert result.time is result.time


def test_summary_equals_the_cli_summary_row(cli: Cli, result: heligear.Result) -> None:
    header, row = csv_rows(cli.summary("simulate", str(BASELINE)))
    assert result.summary_row.split(",") == row
    assert list(result.summary) == header
    for name, text in zip(header, row):
        value = result.summary[name]
        if isinstance(value, float):
            assert value == float(text), name
            assert f"{value!r}" == repr(float(text))
        else:
            assert value == text, name
    assert result.summary["status"] == "ok"
    assert result.case == "case-000"
    assert result.values == {}


def test_summary_metrics_are_the_arrays_measures(result: heligear.Result) -> None:
    # torsional_rms_g is the RMS of the fluctuating torsional acceleration in g.
    a = result.acceleration["torsional"]
    rms_g = np.sqrt(np.mean((a - a.mean()) ** 2)) / 9.80665
    summary_rms = result.summary["torsional_rms_g"]
    assert isinstance(summary_rms, float)
    assert summary_rms == pytest.approx(rms_g, rel=1e-12)
    amp = result.amplitudes("torsional")
    assert amp["rms"] / 9.80665 == summary_rms
    assert list(amp) == ["mean", "rms", "peak", "mesh1", "mesh2", "mesh3"]


def test_spectrum_puts_mesh_orders_on_exact_bins(result: heligear.Result) -> None:
    f, amp = result.spectrum("torsional")
    assert f.dtype == amp.dtype == np.float64
    assert f.shape == amp.shape == (128 * 256 // 2 + 1,)
    # Bin k * recorded_mesh_periods is mesh order k (625 Hz per order).
    k = result.recorded_mesh_periods
    assert f[k] == pytest.approx(625.0)
    # The FFT bin and the mesh-order sum over the folded record are the same
    # DFT bin, rounded differently: within 1e-12 (documented bound
    # (recorded + spp + log2 n) eps, about 1e-13 here).
    mesh1 = result.amplitudes("torsional")["mesh1"]
    assert amp[k] == pytest.approx(mesh1, rel=1e-12)
    assert mesh1 / 9.80665 == result.summary["torsional_mesh1_g"]
    with pytest.raises(ValueError, match="unknown channel 'rotation': expected one of pinion_y"):
        result.spectrum("rotation")


def test_spectra_and_amplitudes_name_their_unit(result: heligear.Result) -> None:
    f, m_s2 = result.spectrum("torsional")
    f_g, g = result.spectrum("torsional", unit="g")
    assert np.array_equal(f, f_g)
    assert np.array_equal(g, m_s2 / 9.80665)
    assert result.spectrum("torsional", unit="m/s^2")[1] is m_s2 or np.array_equal(
        result.spectrum("torsional", unit="m/s^2")[1], m_s2
    )
    k = result.recorded_mesh_periods
    amp_g = result.amplitudes("torsional", unit="g")
    assert amp_g["mesh1"] == result.amplitudes("torsional")["mesh1"] / 9.80665
    assert amp_g["rms"] == result.summary["torsional_rms_g"]
    assert g[k] == pytest.approx(amp_g["mesh1"], rel=1e-12)
    with pytest.raises(ValueError, match='unit: expected "m/s2" or "g", got \'mm/s\''):
        result.spectrum("torsional", unit="mm/s")  # type: ignore[arg-type]


def _lists(x: Any) -> Any:
    return json.loads(json.dumps(x))


def test_parameters_equal_the_cli_params_json(cli: Cli, result: heligear.Result) -> None:
    p = cli.run("params", str(BASELINE), "--json")
    assert p.returncode == 0, p.stderr
    expected = json.loads(p.stdout)
    assert _lists(heligear.params(heligear.load_config(BASELINE))) == expected
    # The result's report is its own case's: scale 1 for the base case, like params.
    assert _lists(result.parameters) == expected
    assert {"resolved", "nondimensional", "modes"} <= set(expected)
    modes = heligear.modes(heligear.load_config(BASELINE))
    assert _lists(modes) == expected["modes"]
    assert [m["frequency_hz"] for m in modes] == sorted(m["frequency_hz"] for m in modes)
    # A fresh copy each time.
    result.parameters["resolved"] = None
    assert result.parameters["resolved"] is not None


def test_result_pickles_with_all_its_arrays(result: heligear.Result) -> None:
    again = pickle.loads(pickle.dumps(result))
    assert again.summary_row == result.summary_row
    assert again.summary == result.summary
    assert again.parameters == result.parameters
    for name in [
        "time",
        "mesh_force",
        "contact_force",
        "dynamic_transmission_error",
        "mesh_deflection",
        "transmission_error",
        "poincare",
        "state",
        "final_state",
    ]:
        a, b = getattr(result, name), getattr(again, name)
        assert np.array_equal(a, b)
        assert not b.flags.writeable
    for c in heligear.CHANNELS:
        assert np.array_equal(result.acceleration[c], again.acceleration[c])
        assert np.array_equal(result.spectrum(c)[1], again.spectrum(c)[1])
        assert result.amplitudes(c) == again.amplitudes(c)
    assert repr(again) == repr(result)


def test_results_ship_to_other_processes() -> None:
    # What concurrent.futures or a cluster scheduler does: pickle the config
    # out, the result back.
    import concurrent.futures
    import multiprocessing

    config = heligear.load_config(BASELINE)
    configs = []
    for scale in (0, 5):
        c = config.copy()
        c.set("pitch_error.scale", scale)
        configs.append(c)
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        remote = list(pool.map(heligear.simulate, configs))
    local = [heligear.simulate(c) for c in configs]
    assert [r.summary_row for r in remote] == [r.summary_row for r in local]
    assert np.array_equal(remote[1].acceleration["torsional"], local[1].acceleration["torsional"])


def test_simulate_ignores_the_sweep_as_the_cli_does(result: heligear.Result) -> None:
    config = heligear.load_config(BASELINE)
    config.set("sweep.operating.speed_rpm", [1000, 2000])
    assert heligear.simulate(config).summary_row == result.summary_row


def test_without_damping_in_separation_the_forces_vanish_while_the_teeth_are_apart() -> None:
    # 7000 rpm with the pitch error scaled by 9: the teeth separate. With
    # mesh.damping_in_separation = false the mesh force is exactly zero
    # while they are apart; with the paper's damping it pulls there, and the
    # contact force is zero there in both.
    config = heligear.load_config(BASELINE)
    config.set("operating.speed_rpm", 7000)
    config.set("pitch_error.scale", 9)
    config.set("solver.recorded_mesh_periods", 32)
    on = heligear.simulate(config)
    config.set("mesh.damping_in_separation", False)
    off = heligear.simulate(config)
    assert off.parameters["derived"]["mesh_damping_in_separation"] is False
    assert on.parameters["derived"]["mesh_damping_in_separation"] is True
    for r in (on, off):
        b = r.parameters["resolved"]["half_backlash"]
        apart = np.abs(r.mesh_deflection) <= b
        assert 0.1 < apart.mean() < 0.9
        assert (r.contact_force[apart] == 0.0).all()
        assert np.array_equal(r.contact_force[~apart], r.mesh_force[~apart])
    b = off.parameters["resolved"]["half_backlash"]
    assert (off.mesh_force[np.abs(off.mesh_deflection) <= b] == 0.0).all()
    assert (on.mesh_force[np.abs(on.mesh_deflection) <= b] < 0.0).any()


def test_params_reports_the_step_guards_verdict_instead_of_refusing() -> None:
    # 8 steps per mesh period are too few for the highest natural frequency:
    # a run refuses them, params shows the parameters with the verdict.
    config = heligear.load_config(BASELINE)
    config.set("solver.steps_per_mesh_period", 8)
    p = heligear.params(config)
    assert p["step_note"].startswith("a run refuses this step count: too few for RK4"), p["step_note"]
    assert "use 93 or more" in p["step_note"]
    assert p["solver"]["steps_per_mesh_period"] == 8
    with pytest.raises(heligear.ConfigError, match="too few for RK4"):
        heligear.simulate(config)


def test_bearing_forces_and_the_dte_match_the_cli_columns(result: heligear.Result) -> None:
    # The same derivations as timeseries.csv: the DTE has zero mean and adds
    # back to the transmission error; the mean bearing forces carry the mean
    # mesh force's components (the bodies do not accelerate on average).
    dte = result.dynamic_transmission_error
    te = result.transmission_error
    assert abs(dte.mean()) < 1e-12 * abs(te.mean())
    # numpy's mean sums pairwise, heligear's in order: they agree to 1e-12.
    assert np.allclose(dte + te.mean(), te, rtol=0, atol=1e-12 * abs(te.mean()))
    f = result.bearing_forces
    assert list(f) == ["pinion_y", "gear_y", "pinion_z", "gear_z"]
    beta = result.parameters["resolved"]["base_helix_angle"]
    fn = result.mesh_force.mean()
    scale = np.abs(result.mesh_force).max()
    for name, component in [
        ("pinion_y", np.cos(beta)),
        ("gear_y", -np.cos(beta)),
        ("pinion_z", -np.sin(beta)),
        ("gear_z", np.sin(beta)),
    ]:
        assert abs(f[name].mean() - component * fn) < 1e-3 * scale, name


def test_the_state_is_the_cli_state_columns_and_ties_to_the_derived_series(
    cli: Cli, result: heligear.Result
) -> None:
    state = result.state
    n = len(result.time)
    assert state.shape == (n, 10)
    assert state.dtype == np.float64
    assert not state.flags.writeable
    assert np.isfinite(state).all()
    assert heligear.STATE_COLUMNS == (
        "y_p_m", "y_g_m", "z_p_m", "z_g_m", "x_m",
        "y_p_m_s", "y_g_m_s", "z_p_m_s", "z_g_m_s", "x_m_s",
    )  # fmt: skip
    # The CLI's timeseries.csv holds the same numbers (shortest round-trip
    # text: equal bit for bit) over the rows it writes.
    out = cli.fresh_dir()
    p = cli.run("simulate", str(BASELINE), "--out", str(out))
    assert p.returncode == 0, p.stderr
    (case,) = (out / "cases").iterdir()
    header, *rows = csv_rows((case / "timeseries.csv").read_text())
    cols = [header.index(c) for c in heligear.STATE_COLUMNS]
    times = np.array([float(r[header.index("time_s")]) for r in rows])
    start = int(np.searchsorted(result.time, times[0]))
    assert np.array_equal(result.time[start : start + len(rows)], times)
    csv_state = np.array([[float(r[c]) for c in cols] for r in rows])
    assert np.array_equal(state[start : start + len(rows)], csv_state)
    # The derived series follow from it. The normal mesh deflection is
    # (x - y_p + y_g - e) cos(beta_b) + (z_p - z_g) sin(beta_b), and the
    # transmission error is x - e, so the deflection less cos(beta_b) times
    # the transmission error is the supports' part: measured 6.4e-16 of the
    # largest deflection (58 um), rounding; 1e-12 still tells a wrong sign
    # or a missing support term (of order 1e-2) apart.
    beta = result.parameters["resolved"]["base_helix_angle"]
    y_p, y_g, z_p, z_g = state[:, 0], state[:, 1], state[:, 2], state[:, 3]
    supports = (y_g - y_p) * np.cos(beta) + (z_p - z_g) * np.sin(beta)
    lhs = result.mesh_deflection - result.transmission_error * np.cos(beta)
    scale = np.abs(result.mesh_deflection).max()
    assert np.abs(lhs - supports).max() < 1e-12 * scale
    # The Poincaré section is the state at the start of each period.
    step = result.steps_per_mesh_period * result.period_mesh_periods
    assert np.array_equal(result.poincare, state[::step][: len(result.poincare)])
