"""The CLI's estimate and report from Python: the same numbers as their
estimate.json and report.json, and the errors a user meets."""

from __future__ import annotations

import json
from typing import Any

import pytest

import heligear
from conftest import BASELINE, Cli


def _json(x: Any) -> Any:
    return json.loads(json.dumps(x))


def test_estimate_equals_the_cli_estimate_json(cli: Cli) -> None:
    out = cli.fresh_dir()
    p = cli.run("estimate", str(BASELINE), "--measured-g", "2.5", "--out", str(out))
    assert p.returncode == 0, p.stderr
    expected = json.loads((out / "estimate.json").read_text())
    got = heligear.estimate(heligear.load_config(BASELINE), 2.5, jobs=2)
    assert _json(got) == expected
    assert got["channel"] == "torsional" and got["measure"] == "mesh1"
    assert 0 < got["estimate"]["amplitude_um"] < 6.5 * 11
    assert got["iso_1328"]["member"] and 1 <= got["iso_1328"]["class"] <= 11
    # Another channel and measure, as --channel and --measure.
    other = heligear.estimate(heligear.load_config(BASELINE), 2.0, channel="torsional", measure="rms")
    out2 = cli.fresh_dir()
    p = cli.run(
        "estimate", str(BASELINE), "--measured-g", "2.0", "--channel", "torsional",
        "--measure", "rms", "--out", str(out2),
    )
    assert p.returncode == 0, p.stderr
    assert _json(other) == json.loads((out2 / "estimate.json").read_text())


def test_estimate_refuses_what_the_cli_refuses(cli: Cli) -> None:
    config = heligear.load_config(BASELINE)
    above = cli.error("estimate", str(BASELINE), "--measured-g", "40")
    with pytest.raises(ValueError) as caught:
        heligear.estimate(config, 40.0)
    assert str(caught.value) == above
    with pytest.raises(ValueError, match="not a number"):
        heligear.estimate(config, float("nan"))
    with pytest.raises(ValueError, match="at least 0 and finite"):
        heligear.estimate(config, -1.0)
    with pytest.raises(ValueError, match="channel: expected one of pinion_y"):
        heligear.estimate(config, 1.0, channel="rotation")
    with pytest.raises(ValueError, match="measure: expected one of"):
        heligear.estimate(config, 1.0, measure="loudness")
    single = config.copy()
    single.remove("sweep")
    with pytest.raises(ValueError, match="over a \\[sweep\\] of \"pitch_error.scale\""):
        heligear.estimate(single, 1.0)


def test_report_equals_the_cli_report_json(cli: Cli) -> None:
    out = cli.fresh_dir()
    p = cli.run("report", str(BASELINE), "--out", str(out))
    assert p.returncode == 0, p.stderr
    expected = json.loads((out / "report.json").read_text())
    got = heligear.report(heligear.load_config(BASELINE), jobs=2)
    assert _json(got) == expected
    assert [pt["scale"] for pt in got["points"]] == [0, 1, 3, 5, 7, 9, 11]
    assert {c["verdict"] for c in got["claims"]} <= {"holds", "holds_with_condition", "does_not_hold"}
    single = heligear.load_config(BASELINE)
    single.remove("sweep")
    with pytest.raises(ValueError, match="needs a \\[sweep\\] over \"pitch_error.scale\""):
        heligear.report(single)
