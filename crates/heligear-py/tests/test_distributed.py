"""heligear.distributed: studies on a Dask LocalCluster of two worker
processes equal the local sweep (to_csv byte for byte), also when a worker
process is killed while its chunk runs.

Skipped when dask.distributed or pyarrow is missing, unless
HELIGEAR_REQUIRE_DASK is set (scripts/test-python.sh sets it).
"""

from __future__ import annotations

import math
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import heligear
import heligear.distributed as hd
from conftest import BASELINE, ROOT

MONTE_CARLO = ROOT / "configs" / "monte-carlo.toml"
# Short runs: the tests check equality, not physics.
QUICK = {"solver.transient_mesh_periods": 20, "solver.recorded_mesh_periods": 16}


def _require_dask() -> Any:
    try:
        import distributed
        import pyarrow  # noqa: F401
    except ImportError as e:
        if os.environ.get("HELIGEAR_REQUIRE_DASK"):
            pytest.fail(f"HELIGEAR_REQUIRE_DASK is set but dask.distributed or pyarrow is missing: {e}")
        pytest.skip(f"dask.distributed and pyarrow are not installed ({e})")
    return distributed


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    distributed = _require_dask()
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=40,  # logging.ERROR: a killed worker is expected here
    ) as cluster, distributed.Client(cluster) as c:
        c.wait_for_workers(2)
        yield c


def _monte_carlo(samples: int, **settings: object) -> heligear.Config:
    config = heligear.load_config(MONTE_CARLO)
    for k, v in {**QUICK, "monte_carlo.samples": samples, **settings}.items():
        config.set(k, v)
    return config


def test_a_monte_carlo_study_equals_the_local_sweep(client: Any) -> None:
    config = _monte_carlo(50)
    local = heligear.sweep(config, jobs=1)
    # Chunks of 7 cases: not a multiple of the kernel's lanes, the last one short.
    for chunk in (7, None, 50):
        s = hd.sweep(config, client=client, chunk_cases=chunk)
        assert s.to_csv() == local.to_csv(), chunk
        assert s.cases == local.cases and s.values == local.values
        assert s.statistics() == local.statistics()
        assert s.exceedance("torsional_rms_g", 0.1) == local.exceedance("torsional_rms_g", 0.1)
        assert s.jumps == local.jumps
    # monte_carlo: the plan's samples and seed replaced.
    other = config.copy()
    other.set("monte_carlo.samples", 30)
    other.set("monte_carlo.seed", 7)
    s = hd.monte_carlo(config, samples=30, seed=7, client=client, chunk_cases=8)
    assert s.to_csv() == heligear.sweep(other, jobs=1).to_csv()
    assert config.get("monte_carlo.samples") == 50  # the caller's config is left as it was


def test_a_grid_sweep_with_failed_cases_equals_the_local_sweep(client: Any) -> None:
    config = heligear.load_config(BASELINE)
    for k, v in QUICK.items():
        config.set(k, v)
    # 1 um: the large pitch errors exceed it, the rows carry the message.
    config.set("solver.divergence_limit_mm", 1e-3)
    grid = {"operating.speed_rpm": [1200, 1500, 1800], "pitch_error.scale": [0, 1, 3, 5, 7]}
    local = heligear.sweep(config, grid, jobs=1)
    assert any(st != "ok" for st in local.status)
    s = hd.sweep(config, grid, client=client, chunk_cases=4)
    assert s.to_csv() == local.to_csv()
    assert s.status == local.status and s.jumps == local.jumps


def test_a_continuation_study_runs_as_one_task(client: Any) -> None:
    config = heligear.load_config(ROOT / "configs" / "sdof-backlash.toml")
    local = heligear.sweep(config, jobs=1)
    s = hd.sweep(config, client=client, chunk_cases=3)
    assert s.to_csv() == local.to_csv()
    assert s.branches == local.branches
    assert s.jumps == local.jumps and s.hysteresis == local.hysteresis


def test_parquet_parts_in_a_shared_folder(client: Any, tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    config = _monte_carlo(24)
    local = heligear.sweep(config, jobs=1)
    out = tmp_path / "parts"
    s = hd.sweep(config, client=client, chunk_cases=10, out=out)
    assert s.to_csv() == local.to_csv()
    parts = sorted(p.name for p in out.iterdir())
    assert parts == ["part-00000.parquet", "part-00001.parquet", "part-00002.parquet"]
    first = pq.read_table(out / "part-00000.parquet")
    assert first.column_names == local.columns
    assert first.column("case").to_pylist() == local.cases[:10]
    # Parts of another run are not mixed in.
    with pytest.raises(FileExistsError, match="holds Parquet parts already"):
        hd.sweep(config, client=client, out=out)


def test_a_worker_killed_mid_run_loses_nothing(client: Any) -> None:
    # Default solver settings and 6 chunks of 240 samples: each chunk runs for
    # a while, so that the worker is killed with a chunk in hand.
    config = heligear.load_config(MONTE_CARLO)
    config.set("monte_carlo.samples", 1440)
    local = heligear.sweep(config, jobs=2)
    pids: dict[str, int] = client.run(os.getpid)
    before = client.run_on_scheduler(_chunks_taken_back)
    found: dict[str, Any] = {}

    def run() -> None:
        try:
            found["sweep"] = hd.sweep(config, client=client, chunk_cases=240)
        except BaseException as e:  # reported by the main thread
            found["error"] = e

    t = threading.Thread(target=run)
    t.start()
    victim = None
    while t.is_alive() and victim is None:
        busy = {w: keys for w, keys in client.processing().items() if keys}
        chunks = [w for w, keys in busy.items() if any("heligear-chunk" in str(k) for k in keys)]
        if len(chunks) == 2:
            victim = chunks[0]
        else:
            time.sleep(0.01)
    assert victim is not None, "the run ended before both workers had a chunk"
    killed_while_running = t.is_alive()
    os.kill(pids[victim], signal.SIGKILL)
    t.join()
    assert "error" not in found, found.get("error")
    assert killed_while_running
    assert found["sweep"].to_csv() == local.to_csv()
    # The scheduler took the killed worker's chunk back and ran it again.
    assert len(client.run_on_scheduler(_chunks_taken_back)) > len(before), "no chunk was taken back"
    # The nanny started a new worker process in its place.
    client.wait_for_workers(2, timeout=120)
    assert pids[victim] not in client.run(os.getpid).values()


def _chunks_taken_back(dask_scheduler: Any) -> list[str]:
    """The chunks that the scheduler took back from a worker while they ran
    (from its transition log)."""
    return [
        str(key)
        for key, start, finish, *_ in dask_scheduler.transition_log
        if "heligear-chunk" in str(key) and start == "processing" and finish == "released"
    ]


def test_chunk_sizes_follow_the_documented_rule() -> None:
    # A few tasks per thread: 10,000 cases on 2 threads, 8 tasks each.
    assert hd.default_chunk_cases(10_000, 2, steps=10_000 * 83_968) == 632
    assert hd.default_chunk_cases(10_000, 2, steps=10_000 * 83_968, lanes=4) == 628
    # Short cases: at least MIN_TASK_STEPS steps per task.
    short = hd.default_chunk_cases(100_000, 8, steps=100_000 * 1_000)
    assert short * 1_000 >= hd.MIN_TASK_STEPS and short % 4 == 0
    assert short == 25_000
    # Never more than the study, and whole batches of the kernel (8 lanes by default).
    assert hd.default_chunk_cases(10, 2, steps=10 * 10**9) == 8
    assert hd.default_chunk_cases(10, 2, steps=10 * 10**9, lanes=4) == 4
    assert hd.default_chunk_cases(3, 2, steps=3 * 1_000) == 3
    assert hd.default_chunk_cases(100, 1, steps=100 * 10**9, lanes=8) == 16
    # The default ranges: whole chunks, then the last two chunks' worth of
    # cases (or up to three) in chunks a quarter as large but of at least
    # MIN_TASK_STEPS / 2 steps, in whole lane batches, covering every case
    # once in order.
    steps = 10_000 * 83_968
    ranges = hd.default_chunk_ranges(10_000, 2, steps=steps)
    sizes = [len(r) for r in ranges]
    assert sizes[:13] == [632] * 13
    assert sizes[13:] == [160] * 11 + [24]
    assert 160 * 83_968 >= hd.MIN_TASK_STEPS / 2 and 160 % 8 == 0
    assert [i for r in ranges for i in r] == list(range(10_000))
    # Short cases: fewer whole chunks (4 of 25,000) than threads (8) are all
    # tail, in chunks of MIN_TASK_STEPS / 2 steps, so that every thread has
    # one; a study of one small chunk stays one.
    short = [len(r) for r in hd.default_chunk_ranges(100_000, 8, steps=100_000 * 1_000)]
    assert short == [12_504] * 7 + [12_472]
    assert hd.default_chunk_ranges(3, 2, steps=3 * 1_000) == [range(0, 3)]
    assert hd.default_chunk_ranges(0, 2) == []
    ranges = hd.chunk_ranges(50, 7)
    assert [r.start for r in ranges] == list(range(0, 50, 7)) and ranges[-1] == range(49, 50)
    with pytest.raises(ValueError, match="chunk_cases must be 1 or more"):
        hd.chunk_ranges(50, 0)


def test_bad_input_is_refused_before_anything_runs(client: Any) -> None:
    config = _monte_carlo(10)
    config.set("operating.speed_rpm", -100)
    with pytest.raises(heligear.ConfigError, match="speed_rpm"):
        hd.sweep(config, client=client)
    with pytest.raises(heligear.ConfigError, match=r"no \[monte_carlo\] plan"):
        hd.monte_carlo(heligear.load_config(BASELINE), client=client)
    with pytest.raises(TypeError, match="chunk_cases must be a number"):
        hd.sweep(_monte_carlo(10), client=client, chunk_cases=2.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="jobs must be"):
        hd.sweep(_monte_carlo(10), client=client, jobs=0)


def test_cases_runs_a_range_of_the_whole_study() -> None:
    config = _monte_carlo(12)
    whole = heligear.sweep(config, jobs=1)
    part = heligear.sweep(config, jobs=1, cases=range(5, 9))
    assert part.rows == whole.rows[5:9] and part.cases == whole.cases[5:9]
    kept = heligear.sweep(config, jobs=1, cases=range(0, 2), keep_results=True)
    assert [r.summary_row for r in kept.results if r is not None] == whole.rows[:2]
    assert len(heligear.sweep(config, cases=range(12, 12))) == 0
    with pytest.raises(ValueError, match=r"not within the study's 12 cases"):
        heligear.sweep(config, cases=range(10, 13))
    with pytest.raises(TypeError, match="cases must be a range"):
        heligear.sweep(config, cases=[1, 2])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="continuation"):
        heligear.sweep(heligear.load_config(ROOT / "configs" / "sdof-backlash.toml"), cases=range(0, 2))


def test_without_dask_the_error_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r"pip install heligear\[dask\]"):
        hd.sweep(_monte_carlo(4))


def test_a_worker_with_another_heligear_refuses_its_chunk() -> None:
    with pytest.raises(RuntimeError, match="install the same version on the workers"):
        hd._run_chunk(_monte_carlo(4), (0, 2), 1, None, "0.0.0-other")


def test_the_assembly_takes_chunks_in_any_order_and_refuses_bad_ones() -> None:
    from heligear._heligear import _Assembly, _plan

    _require_dask()
    config = _monte_carlo(20)
    planned = _plan(config)[0]
    whole = heligear.sweep(config, jobs=1)

    def part(a: int, b: int, of: heligear.Config = config) -> dict[str, Any]:
        columns: dict[str, Any] = heligear.sweep(of, jobs=1, cases=range(a, b)).to_arrow().to_pydict()
        return columns

    # Chunks in the order they finish, not the case order.
    assembly = _Assembly(planned)
    for a, b in [(12, 20), (0, 5), (5, 12)]:
        assembly.add(part(a, b))
    assert len(assembly) == 20
    assert assembly.finish().to_csv() == whole.to_csv()

    assembly = _Assembly(planned)
    assembly.add(part(0, 8))
    # A chunk given twice, or overlapping one already in, is refused whole.
    with pytest.raises(ValueError, match="case-006 is given twice"):
        assembly.add(part(6, 10))
    assert len(assembly) == 8
    twice = part(8, 10)
    for k in twice:
        twice[k] = twice[k] * 2
    with pytest.raises(ValueError, match="is given twice"):
        assembly.add(twice)
    # Missing runs are named.
    with pytest.raises(ValueError, match=r"12 of the study's 20 runs are missing \(first: case-008, case-009, case-010"):
        assembly.finish()
    # Rows of another config (another seed draws other values).
    other = config.copy()
    other.set("monte_carlo.seed", 99)
    with pytest.raises(ValueError, match="the columns are of another config"):
        assembly.add(part(8, 10, other))
    # Columns that are not this study's summary.
    bad = part(8, 10)
    bad.pop("torsional_rms_g")
    with pytest.raises(ValueError, match="not this study's summary"):
        assembly.add(bad)
    # A metric missing in a run that is ok.
    gap = part(8, 10)
    gap["torsional_rms_g"][0] = None
    with pytest.raises(ValueError, match="torsional_rms_g is missing in a run that is ok"):
        assembly.add(gap)
    assert len(assembly) == 8


def test_a_lumped_config_without_the_iso_dynamic_factor_equals_the_local_sweep(client: Any) -> None:
    # A lumped config has no geometry for ISO 6336's K_v: its column is
    # empty in runs that are ok, and null in the chunks' tables.
    config = heligear.load_config(ROOT / "configs" / "baseline-lumped.toml")
    for k, v in QUICK.items():
        config.set(k, v)
    grid = {"pitch_error.scale": [0, 1, 3]}
    local = heligear.sweep(config, grid, jobs=1)
    assert all(st == "ok" for st in local.status)
    assert all(math.isnan(v) for v in local["kv_iso6336"])
    s = hd.sweep(config, grid, client=client, chunk_cases=2)
    assert s.to_csv() == local.to_csv()


def test_progress_shows_dasks_bar_and_changes_nothing(client: Any, capsys: pytest.CaptureFixture[str]) -> None:
    config = _monte_carlo(24)
    local = heligear.sweep(config, jobs=1)
    s = hd.sweep(config, client=client, chunk_cases=8, progress=True)
    assert s.to_csv() == local.to_csv()
    assert "100% Completed" in capsys.readouterr().out


def test_a_client_that_is_not_the_default_runs_the_study() -> None:
    # In a process of its own: the module's client is the default here.
    _require_dask()
    code = f"""
import heligear, heligear.distributed as hd
from distributed import Client, LocalCluster
config = heligear.load_config({str(MONTE_CARLO)!r})
for k, v in {QUICK!r}.items():
    config.set(k, v)
config.set("monte_carlo.samples", 12)
with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
    with Client(cluster, set_as_default=False) as client:
        s = hd.sweep(config, client=client, chunk_cases=4, progress=True)
assert s.to_csv() == heligear.sweep(config, jobs=1).to_csv()
print("equal")
"""
    import subprocess

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "equal" in done.stdout and "100% Completed" in done.stdout
