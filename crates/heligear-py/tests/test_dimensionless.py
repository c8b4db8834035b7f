"""The dimensionless form (configs/sdof-backlash.toml) from Python.

Its summary holds the torsional channel alone, named in the form's own units
(`delta_pp_rms`: the RMS of delta'' itself, not divided by g), as the CLI's
summary.csv does.
"""

from __future__ import annotations

import pickle

import heligear
from conftest import ROOT, Cli

SDOF = ROOT / "configs" / "sdof-backlash.toml"
SHORT = {"solver.transient_mesh_periods": 20, "solver.recorded_mesh_periods": 8}
METRICS = [
    "delta_pp_rms",
    "delta_pp_peak",
    "delta_pp_mesh1",
    "delta_pp_mesh2",
    "delta_pp_mesh3",
    "separation_fraction",
    "backside_fraction",
    "kv_peak",
    "kv_rms",
    "dte_rms",
    "dte_pp",
    "dte_mesh1",
    "dte_mesh2",
    "dte_mesh3",
    "static_te",
]


def short_config() -> heligear.Config:
    config = heligear.load_config(SDOF)
    for k, v in SHORT.items():
        config.set(k, v)
    return config


def test_a_dimensionless_sweep_has_the_clis_dimensionless_columns(cli: Cli) -> None:
    omegas = [0.8, 1.2]
    s = heligear.sweep(short_config(), {"dimensionless.omega": omegas}, jobs=2)
    assert s.columns == ["case", "status", "branch", "dimensionless.omega", *METRICS]
    out = cli.fresh_dir()
    args = ["sweep", str(SDOF), "--summary-only", "--out", str(out)]
    for k, v in SHORT.items():
        args += ["--set", f"{k}={v}"]
    args += ["--set", f"sweep.dimensionless.omega={omegas}"]
    p = cli.run(*args)
    assert p.returncode == 0, p.stderr
    assert s.to_csv() == (out / "summary.csv").read_text()
    assert all(j["column"] in ("delta_pp_rms", "delta_pp_mesh1") for j in s.jumps)
    again = pickle.loads(pickle.dumps(s))
    assert again.to_csv() == s.to_csv()


def test_a_dimensionless_result_measures_delta_pp_itself() -> None:
    r = heligear.simulate(short_config())
    assert list(r.summary)[-len(METRICS) :] == METRICS
    assert r.summary["delta_pp_rms"] == r.amplitudes("torsional")["rms"]
    assert r.summary["delta_pp_mesh1"] == r.amplitudes("torsional")["mesh1"]


def test_a_dimensionless_result_reprs_and_pickles() -> None:
    r = heligear.simulate(short_config())
    assert repr(r).startswith("Result(case='case-000', samples=") and "delta_pp_rms=" in repr(r)
    again = pickle.loads(pickle.dumps(r))
    assert again.summary == r.summary
    # So does a run of a continuation sweep, whose header has a branch.
    s = heligear.sweep(short_config(), {"dimensionless.omega": [0.8, 1.2]}, keep_results=True)
    first = s.results[0]
    assert first is not None and first.case.endswith("-up")
    assert pickle.loads(pickle.dumps(first)).summary_row == first.summary_row
