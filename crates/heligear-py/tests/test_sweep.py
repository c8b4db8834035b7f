"""sweep: the paper's pitch-error study, against the CLI, on 1 and 2 threads."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import heligear
from conftest import BASELINE, PAPER_SCALES, ROOT, Cli, csv_rows


@pytest.fixture(scope="module")
def paper() -> heligear.Sweep:
    config = heligear.load_config(BASELINE)
    return heligear.sweep(config, {"pitch_error.scale": PAPER_SCALES}, jobs=2, keep_results=True)


def test_sweep_equals_the_cli_summary_csv(cli: Cli, paper: heligear.Sweep) -> None:
    expected = cli.summary("sweep", BASELINE, "-j", "2")
    assert paper.to_csv() == expected
    rows = csv_rows(expected)
    assert paper.header == rows[0]
    assert [r.split(",") for r in paper.rows] == rows[1:]
    for summary, row in zip(paper.summary, rows[1:]):
        assert [v if isinstance(v, str) else repr(float(v)) for v in summary.values()] == [
            v if k < 2 else repr(float(v)) for k, v in enumerate(row)
        ]


def test_sweep_does_not_depend_on_the_thread_count(paper: heligear.Sweep) -> None:
    config = heligear.load_config(BASELINE)
    one = heligear.sweep(config, {"pitch_error.scale": PAPER_SCALES}, jobs=1)
    two = heligear.sweep(config, {"pitch_error.scale": PAPER_SCALES}, jobs=2)
    every = heligear.sweep(config)  # the config's own [sweep], all cores
    assert one.to_csv() == two.to_csv() == every.to_csv() == paper.to_csv()
    for name in paper.columns:
        assert np.array_equal(one[name], two[name]), name


def test_columns_are_numpy_arrays(paper: heligear.Sweep) -> None:
    assert len(paper) == 7
    assert paper.sweep_paths == ["pitch_error.scale"]
    assert paper.cases == [f"case-{k:03}" for k in range(7)]
    assert paper.status == ["ok"] * 7
    assert paper.values[2] == {"pitch_error.scale": 3}
    assert type(paper.values[2]["pitch_error.scale"]) is int
    assert paper.columns == paper.header
    cols = paper.to_numpy()
    assert list(cols) == paper.header[2:]
    for c in cols.values():
        assert c.dtype == np.float64 and c.shape == (7,)
    assert cols["pitch_error.scale"].tolist() == [float(s) for s in PAPER_SCALES]
    # The paper's finding: above scale 1 the torsional response grows with the error.
    rms = paper["torsional_rms_g"]
    assert (np.diff(rms[1:]) > 0).all()
    with pytest.raises(KeyError):
        paper["no_such_column"]


def test_per_case_results_match_the_rows(paper: heligear.Sweep) -> None:
    results = paper.results
    assert len(results) == 7
    for r, row in zip(results, paper.rows):
        assert r is not None
        assert r.summary_row == row
    r3 = results[3]
    assert r3 is not None
    assert r3.values == {"pitch_error.scale": 5}
    assert list(r3.summary)[:3] == ["case", "status", "pitch_error.scale"]
    # The same case simulated alone gives the same arrays.
    config = heligear.load_config(BASELINE)
    config.set("pitch_error.scale", 5)
    alone = heligear.simulate(config)
    assert np.array_equal(alone.acceleration["torsional"], r3.acceleration["torsional"])
    with pytest.raises(ValueError, match="keep_results=True"):
        heligear.sweep(config, {"pitch_error.scale": [0]}).results


def test_sweep_with_failed_cases_keeps_going(cli: Cli) -> None:
    config = heligear.load_config(BASELINE)
    # 1 um: the static deflection stays inside, the large errors do not.
    config.set("solver.divergence_limit_mm", 1e-3)
    s = heligear.sweep(config, keep_results=True)
    expected = cli.summary("sweep", BASELINE, "--set", "solver.divergence_limit_mm=1e-3")
    assert s.to_csv() == expected
    failed = [k for k, st in enumerate(s.status) if st != "ok"]
    assert failed, "expected some cases to exceed 1 um"
    for k in failed:
        assert s.results[k] is None
        assert np.isnan(s["torsional_rms_g"][k])


def test_two_swept_paths_expand_first_slowest(cli: Cli) -> None:
    config = heligear.load_config(BASELINE)
    grid = {"operating.speed_rpm": [1200, 1800], "pitch_error.scale": [0, 3]}
    s = heligear.sweep(config, grid, jobs=2)
    assert s.values == [
        {"operating.speed_rpm": 1200, "pitch_error.scale": 0},
        {"operating.speed_rpm": 1200, "pitch_error.scale": 3},
        {"operating.speed_rpm": 1800, "pitch_error.scale": 0},
        {"operating.speed_rpm": 1800, "pitch_error.scale": 3},
    ]
    expected = cli.summary(
        "sweep",
        BASELINE,
        "--set",
        "sweep.pitch_error.scale=[0, 3]",
        "--set",
        "sweep.operating.speed_rpm=[1200, 1800]",
    )
    # The CLI's sweep table lists scale first (it was in the file); compare by case values.
    cli_rows = {tuple(r[2:4]): r[4:] for r in csv_rows(expected)[1:]}
    for row in csv_rows(s.to_csv())[1:]:
        speed, scale = row[2], row[3]
        assert cli_rows[(scale, speed)] == row[4:]


def test_to_pandas() -> None:
    pd = pytest.importorskip("pandas")
    config = heligear.load_config(BASELINE)
    s = heligear.sweep(config, {"pitch_error.scale": [0, 1]})
    df = s.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == s.header
    assert df["torsional_rms_g"].tolist() == s["torsional_rms_g"].tolist()
    assert df["case"].tolist() == s.cases == ["case-000", "case-001"]
    assert df["pitch_error.scale"].tolist() == [0.0, 1.0]


def test_sweep_pickles_with_its_results(paper: heligear.Sweep) -> None:
    again = pickle.loads(pickle.dumps(paper))
    assert again.to_csv() == paper.to_csv()
    assert again.header == paper.header
    r = again.results[6]
    assert r is not None
    assert np.array_equal(r.time, paper.results[6].time)  # type: ignore[union-attr]


def test_jobs_are_bounded() -> None:
    config = heligear.load_config(BASELINE)
    config.set("solver.transient_mesh_periods", 4)
    config.set("solver.recorded_mesh_periods", 4)
    with pytest.raises(ValueError, match="jobs must be a number of threads"):
        heligear.sweep(config, jobs=-1)
    # 0 is one thread per core, as None and as the CLI's --jobs 0; far more
    # threads than cores are not started, with a warning, and the results
    # do not change.
    scales = {"pitch_error.scale": [0, 1, 3]}
    base = heligear.sweep(config, scales).to_csv()
    assert heligear.sweep(config, scales, jobs=0).to_csv() == base
    with pytest.warns(RuntimeWarning, match="threads asked for"):
        huge = heligear.sweep(config, scales, jobs=2**62)
    assert huge.to_csv() == base


def test_continuation_sweeps_equal_the_cli_with_branches_jumps_and_bands(cli: Cli) -> None:
    config = heligear.load_config(ROOT / "configs" / "sdof-backlash.toml")
    s = heligear.sweep(config, jobs=2)
    out = cli.fresh_dir()
    p = cli.run("sweep", str(config.source_name), "--summary-only", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert s.to_csv() == (out / "summary.csv").read_text()
    assert s.header[:3] == ["case", "status", "branch"]
    n = len(s) // 2
    assert s.branches == ["up"] * n + ["down"] * n
    assert s.cases[0].endswith("-up") and s.cases[-1].endswith("-down")
    assert s[0]["branch"] == "up" and s[-1]["branch"] == "down"
    assert s["branch"] == s.branches
    jumps = csv_rows((out / "jumps.csv").read_text())[1:]
    bands = csv_rows((out / "hysteresis.csv").read_text())[1:]
    assert len(s.jumps) == len(jumps) >= 2
    for jump, row in zip(s.jumps, jumps):
        assert [jump["parameter"], jump["branch"], jump["others"], jump["column"]] == row[:4]
        assert [repr(x) for x in jump["step"]["x"]] == [repr(float(v)) for v in row[4:6]]
        assert [jump["kind"], jump["basis"]] == row[10:12]
    assert {j["branch"] for j in s.jumps} == {"up", "down"}
    assert len(s.hysteresis) == len(bands) >= 1
    for band, row in zip(s.hysteresis, bands):
        assert [repr(x) for x in band["band"]["x"]] == [repr(float(v)) for v in row[3:5]]
    # simulate drops [continuation] and [sweep], as the CLI does.
    assert heligear.simulate(config).summary["status"] == "ok"
    again = pickle.loads(pickle.dumps(s))
    assert again.to_csv() == s.to_csv() and again.branches == s.branches
    assert again.jumps == s.jumps and again.hysteresis == s.hysteresis


def test_a_sweep_is_a_sequence_of_rows_and_a_table_of_columns(paper: heligear.Sweep) -> None:
    rows = list(paper)
    assert len(rows) == len(paper) == 7
    assert rows == paper.summary
    assert paper[0] == rows[0] and paper[-1] == rows[6]
    assert paper[1:3] == rows[1:3] and paper[::3] == rows[::3]
    assert rows[3]["case"] == "case-003" and rows[3]["pitch_error.scale"] == 5
    assert rows[3]["torsional_rms_g"] == paper["torsional_rms_g"][3]
    with pytest.raises(IndexError):
        paper[7]
    with pytest.raises(IndexError):
        paper[-8]
    with pytest.raises(TypeError, match="row number, a slice or a column name"):
        paper[1.5]  # type: ignore[call-overload]
    assert paper["case"] == paper.cases and paper["status"] == ["ok"] * 7
    assert "torsional_rms_g" in paper and "case" in paper and "nope" not in paper
    d = paper.to_dict()
    assert list(d) == paper.columns
    assert d["case"] == paper.cases
    assert np.array_equal(d["torsional_rms_g"], paper["torsional_rms_g"])


def test_a_monte_carlo_study_runs_its_samples_and_reports_their_statistics(cli: Cli) -> None:
    config = heligear.load_config(ROOT / "configs" / "monte-carlo.toml")
    quick = {"solver.transient_mesh_periods": 20, "solver.recorded_mesh_periods": 16, "monte_carlo.samples": 40}
    args = []
    for k, v in quick.items():
        config.set(k, v)
        args += ["--set", f"{k}={v}"]
    s = heligear.sweep(config, jobs=2)
    assert s.to_csv() == cli.summary("sweep", ROOT / "configs" / "monte-carlo.toml", *args)
    assert s.sweep_paths == ["mesh.backlash_um", "mesh.damping_ratio", "operating.pinion_torque_nm", "pitch_error.scale"]
    assert all(60 <= v["mesh.backlash_um"] <= 140 for v in s.values)
    stats = s.statistics()
    rms = stats["torsional_rms_g"]
    column = s["torsional_rms_g"]
    assert rms["n"] == 40
    assert rms["mean"]["value"] == pytest.approx(float(np.mean(column)), rel=1e-12)
    assert rms["std"] == pytest.approx(float(np.std(column, ddof=1)), rel=1e-12)
    q = dict((p, est) for p, est in rms["quantiles"])
    assert q[0.5]["value"] == pytest.approx(float(np.quantile(column, 0.5)), rel=1e-12)
    assert q[0.5]["low"] <= q[0.5]["value"] <= q[0.5]["high"]
    median = float(np.median(column))
    e = s.exceedance("torsional_rms_g", median)
    assert e["n"] == 40 and e["exceeding"] == 20
    assert e["probability"]["low"] < 0.5 < e["probability"]["high"]
    with pytest.raises(KeyError):
        s.exceedance("nope", 1.0)
    # A limit that is no number is refused, as monte_carlo.limits refuses it.
    for limit in [float("nan"), float("inf")]:
        with pytest.raises(ValueError, match="expected a finite number"):
            s.exceedance("torsional_rms_g", limit)
    # The rank correlations are the CLI's sensitivity.csv, row for row.
    out = cli.fresh_dir()
    p = cli.run("sweep", str(ROOT / "configs" / "monte-carlo.toml"), "--out", str(out), "--summary-only", *args)
    assert p.returncode == 0, p.stderr
    rows = csv_rows((out / "sensitivity.csv").read_text())
    sens = s.sensitivity()
    assert len(sens) == len(rows) - 1 == 4 * len(stats)
    for got, row in zip(sens, rows[1:]):
        assert [got["input"], got["metric"], str(got["n"])] == row[:3]
        # Bit for bit, NaN (a constant metric) as NaN.
        np.testing.assert_array_equal([got["rho"][k] for k in ("value", "low", "high")], [float(v) for v in row[3:]])
    top = max((r for r in sens if r["metric"] == "torsional_rms_g"), key=lambda r: abs(r["rho"]["value"]))
    assert top["input"] == "operating.pinion_torque_nm"


def test_steep_steps_are_refined_as_the_cli_refines_them(cli: Cli) -> None:
    # The flanks of the linear resonances along the speed sweep: bisected,
    # they shrink with the interval, so they are steep, not jumps.
    config = heligear.load_config(ROOT / "configs" / "speed-sweep.toml")
    quick = {"solver.transient_mesh_periods": 20, "solver.recorded_mesh_periods": 16}
    args = []
    for k, v in quick.items():
        config.set(k, v)
        args += ["--set", f"{k}={v}"]
    s = heligear.sweep(config, jobs=2)
    out = cli.fresh_dir()
    p = cli.run("sweep", str(config.source_name), "--summary-only", "--out", str(out), *args)
    assert p.returncode == 0, p.stderr
    rows = csv_rows((out / "jumps.csv").read_text())
    assert len(s.jumps) == len(rows) - 1 > 0
    for jump, row in zip(s.jumps, rows[1:]):
        assert [jump["parameter"], jump["branch"], jump["column"]] == [row[0], row[1], row[3]]
        assert [jump["kind"], jump["basis"]] == row[10:12] == ["steep", "refined"]
        assert repr(jump["refinement"]["remaining_fraction"]) == repr(float(row[14]))


def test_an_assembled_system_sweeps_as_the_cli_does(cli: Cli) -> None:
    # The baseline mesh with its pinion on a flexible input shaft driven by
    # a motor and a load behind the gear: a system, not the pair alone.
    path = ROOT / "configs" / "motor-shaft-load.toml"
    config = heligear.load_config(path)
    config.set("solver.transient_mesh_periods", 20)
    config.set("solver.recorded_mesh_periods", 16)
    ours = heligear.sweep(config, jobs=2)
    expected = cli.summary(
        "sweep",
        path,
        "--set",
        "solver.transient_mesh_periods=20",
        "--set",
        "solver.recorded_mesh_periods=16",
    )
    assert ours.to_csv() == expected
    assert ours.status == ["ok"] * 6
    assert ours.sweep_paths == ["couplings.input_shaft.torsional_stiffness_nm_per_rad"]
    # The system's coordinates and natural frequencies in params; the pair
    # alone has no such entry.
    system = heligear.params(config)["system"]
    assert system["coordinates"] == ["y_p", "y_g", "z_p", "z_g", "x", "phi_input_shaft"]
    assert len(system["natural_frequencies_hz"]) == 6
    assert "system" not in heligear.params(heligear.load_config(ROOT / "configs" / "baseline.toml"))
