"""The Python sweep against the golden outputs committed under tests/golden/.

The CLI's golden test (crates/heligear-cli/tests/golden.rs) pins the bytes the
command line writes; these pin the same bytes from Python, with full solver
settings, so that both fronts stay on the numbers heligear has always given.
"""

from __future__ import annotations

import pytest

import heligear
from conftest import ROOT

GOLDEN = ROOT / "tests" / "golden"


@pytest.mark.parametrize(
    ("config", "golden"),
    [("baseline.toml", "baseline-summary"), ("baseline-lumped.toml", "baseline-lumped-summary")],
)
def test_sweep_writes_the_golden_summary(config: str, golden: str) -> None:
    sweep = heligear.sweep(heligear.load_config(ROOT / "configs" / config), jobs=2)
    assert sweep.to_csv() == (GOLDEN / golden / "summary.csv").read_text()


def test_kept_results_give_the_golden_summary_too() -> None:
    sweep = heligear.sweep(
        heligear.load_config(ROOT / "configs" / "baseline-lumped.toml"), jobs=2, keep_results=True
    )
    assert sweep.to_csv() == (GOLDEN / "baseline-lumped-summary" / "summary.csv").read_text()
