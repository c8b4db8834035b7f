"""Parquet run folders (`heligear sweep --format parquet`) read by pyarrow
and DuckDB, as an analyst would: every value equals the CSV run's to the bit
(the CSV files hold shortest round-trip digits, so `float(text)` is the
double), each dataset has one row group per run and a `case` column, and
units and the config hash are in the metadata.

pyarrow and duckdb are installed by scripts/test-python.sh into its own
environment; they are not requirements of the wheel.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from conftest import ROOT, Cli, csv_rows

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")
duckdb = pytest.importorskip("duckdb")

QUICK = [
    "--set",
    "solver.transient_mesh_periods=20",
    "--set",
    "solver.recorded_mesh_periods=16",
    "--set",
    "output.timeseries_mesh_periods=4",
    "--set",
    "sweep.pitch_error.scale=[0, 2, 4]",
]


@pytest.fixture(scope="module")
def runs(cli: Cli) -> tuple[Path, Path]:
    config = str(ROOT / "configs" / "baseline-lumped.toml")
    csv_dir, pq_dir = cli.fresh_dir(), cli.fresh_dir()
    for out, fmt in ((csv_dir, "csv"), (pq_dir, "parquet")):
        p = cli.run("sweep", config, *QUICK, "--format", fmt, "--out", str(out))
        assert p.returncode == 0, p.stderr
    return csv_dir, pq_dir


def same(value: object, text: str) -> bool:
    if value is None:
        return text == ""
    if isinstance(value, float):
        want = float(text)
        return value == want or (math.isnan(value) and math.isnan(want))
    if isinstance(value, int):
        return value == int(text)
    return str(value) == text


def test_summary_parquet_equals_summary_csv(runs: tuple[Path, Path]) -> None:
    csv_dir, pq_dir = runs
    table = pq.read_table(pq_dir / "summary.parquet")
    rows = csv_rows((csv_dir / "summary.csv").read_text())
    header, body = rows[0], rows[1:]
    assert table.column_names == header
    assert table.schema.field("pitch_error.scale").type == pa.float64()
    assert table.schema.field("torsional_rms_g").metadata == {b"unit": b"g"}
    meta = pq.read_metadata(pq_dir / "summary.parquet").metadata
    run = json.loads((pq_dir / "run.json").read_text())
    assert meta[b"config_hash"].decode() == run["config_hash"]
    data = table.to_pydict()
    for r, row in enumerate(body):
        for name, text in zip(header, row):
            assert same(data[name][r], text), (name, r, data[name][r], text)


@pytest.mark.parametrize("name", ["timeseries", "spectrum", "poincare"])
def test_datasets_equal_the_case_files(runs: tuple[Path, Path], name: str) -> None:
    csv_dir, pq_dir = runs
    path = pq_dir / f"{name}.parquet"
    cases = [r[0] for r in csv_rows((csv_dir / "summary.csv").read_text())[1:]]
    assert pq.ParquetFile(path).num_row_groups == len(cases)
    data = pq.read_table(path).to_pydict()
    at = 0
    for case in cases:
        rows = csv_rows((csv_dir / "cases" / case / f"{name}.csv").read_text())
        header, body = rows[0], rows[1:]
        for row in body:
            assert data["case"][at] == case
            for col, text in zip(header, row):
                assert same(data[col][at], text), (case, col, at)
            at += 1
    assert at == len(data["case"])


@pytest.mark.parametrize("name", ["timeseries", "spectrum", "poincare"])
def test_pages_carry_checksums_that_pyarrow_checks(
    runs: tuple[Path, Path], name: str, tmp_path: Path
) -> None:
    _, pq_dir = runs
    path = pq_dir / f"{name}.parquet"
    checked = pq.read_table(path, page_checksum_verification=True)
    assert checked.equals(pq.read_table(path))
    # 8 bytes of 0xff among the values of the middle row group's last
    # column: read without the check, a wrong value; with it, refused.
    meta = pq.ParquetFile(path).metadata
    group = meta.row_group(meta.num_row_groups // 2)
    column = group.column(group.num_columns - 1)
    at = column.data_page_offset + column.total_compressed_size // 2
    damaged = tmp_path / f"{name}.parquet"
    data = bytearray(path.read_bytes())
    data[at : at + 8] = b"\xff" * 8
    damaged.write_bytes(bytes(data))
    with pytest.raises((OSError, ValueError), match="(?i)crc|checksum"):
        pq.read_table(damaged, page_checksum_verification=True)


def test_duckdb_queries_the_datasets(runs: tuple[Path, Path]) -> None:
    csv_dir, pq_dir = runs
    con = duckdb.connect()
    counts = con.execute(
        f"select \"case\", count(*) from '{pq_dir / 'timeseries.parquet'}' group by \"case\" order by \"case\""
    ).fetchall()
    want = [(c, len(csv_rows((csv_dir / "cases" / c / "timeseries.csv").read_text())) - 1) for c in ("case-000", "case-001", "case-002")]
    assert counts == want
    # The largest torsional RMS from SQL is the summary's, to the bit.
    (top,) = con.execute(f"select max(torsional_rms_g) from '{pq_dir / 'summary.parquet'}'").fetchone()
    rows = csv_rows((csv_dir / "summary.csv").read_text())
    col = rows[0].index("torsional_rms_g")
    assert top == max(float(r[col]) for r in rows[1:])
    # A spectral line joined with its case's swept value.
    got = con.execute(
        f"""select s."pitch_error.scale", t.torsional_g
            from '{pq_dir / 'spectrum.parquet'}' t join '{pq_dir / 'summary.parquet'}' s using ("case")
            where t.mesh_order = 1 order by s."pitch_error.scale" """
    ).fetchall()
    assert [g[0] for g in got] == [0.0, 2.0, 4.0]
    summary = {r[0]: r for r in rows[1:]}
    mesh1 = rows[0].index("torsional_mesh1_g")
    for (_, amp), case in zip(got, sorted(summary)):
        assert amp == pytest.approx(float(summary[case][mesh1]), rel=1e-12)


pd = pytest.importorskip("pandas")
pl = pytest.importorskip("polars")


@pytest.mark.parametrize("name", ["summary", "timeseries", "spectrum", "poincare"])
def test_read_run_gives_the_same_frame_from_csv_and_parquet(runs: tuple[Path, Path], name: str) -> None:
    import heligear

    csv_dir, pq_dir = runs
    a = heligear.read_run(csv_dir, name, backend="pandas")
    b = heligear.read_run(pq_dir, name, backend="pandas")
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b) > 0
    # A per-run table's run names are categorical either way (one
    # dictionary entry per run); the summary's are plain strings.
    if name != "summary":
        assert a["case"].dtype == b["case"].dtype == "category"
    else:
        assert a["case"].dtype == b["case"].dtype
    for col in a.columns:
        x, y = a[col].tolist(), b[col].tolist()
        assert x == y or all(u == v or (u != u and v != v) for u, v in zip(x, y)), col
    # polars and arrow hold the same values.
    p = heligear.read_run(pq_dir, name, backend="polars")
    t = heligear.read_run(csv_dir, name, backend="arrow")
    assert p.columns == list(b.columns) == t.column_names
    num = [c for c in b.columns if b[c].dtype.kind == "f"]

    def nan_as_none(values: list[Any]) -> list[Any]:
        # A metric without a value is null in arrow and polars, NaN in pandas.
        return [None if v is None or v != v else v for v in values]

    for col in num:
        assert nan_as_none(p[col].to_list()) == nan_as_none(b[col].tolist()) == nan_as_none(t.column(col).to_pylist()), col


def test_read_run_refuses_what_a_folder_lacks(cli: Cli, tmp_path: Path) -> None:
    import heligear

    with pytest.raises(FileNotFoundError, match="not a finished heligear run folder"):
        heligear.read_run(tmp_path)
    out = cli.fresh_dir()
    p = cli.run("sweep", str(ROOT / "configs" / "baseline-lumped.toml"), *QUICK, "--summary-only", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert len(heligear.read_run(out)) == 3
    with pytest.raises(FileNotFoundError, match="no timeseries data"):
        heligear.read_run(out, "timeseries")
    with pytest.raises(ValueError, match="expected one of"):
        heligear.read_run(out, "cases")
    with pytest.raises(ValueError, match="backend"):
        heligear.read_run(out, backend="excel")


def test_sweep_frames_equal_the_clis_summary_parquet(runs: tuple[Path, Path]) -> None:
    import heligear

    _, pq_dir = runs
    config = heligear.load_config(ROOT / "configs" / "baseline-lumped.toml")
    for assignment in QUICK[1::2]:
        path, _, value = assignment.partition("=")
        if not path.startswith("sweep."):
            config.set(path, int(value))
    s = heligear.sweep(config, {"pitch_error.scale": [0, 2, 4]})
    cli_table = pq.read_table(pq_dir / "summary.parquet")
    arrow = s.to_arrow()
    assert arrow.column_names == cli_table.column_names
    for col in cli_table.column_names:
        assert arrow.column(col).to_pylist() == cli_table.column(col).to_pylist(), col
    # The same fields: types, nullability and units.
    for field in cli_table.schema:
        assert arrow.schema.field(field.name).equals(field, check_metadata=True), field
    polars = s.to_polars()
    assert polars.columns == cli_table.column_names
    assert polars["torsional_rms_g"].to_list() == cli_table.column("torsional_rms_g").to_pylist()


def _table_of_python_values(s: Any) -> Any:
    """The Table pyarrow makes of a Sweep's columns as Python values: text as
    string, numbers as double, a metric without a value (NaN) null."""
    columns = {}
    for name in s.columns:
        column = s[name]
        if isinstance(column, list):
            columns[name] = pa.array(column, type=pa.string())
        else:
            nulls = name not in s.sweep_paths
            columns[name] = pa.array(list(column), type=pa.float64(), from_pandas=nulls)
    return pa.table(columns)


def test_to_arrow_is_the_table_of_the_columns_and_imports_no_pandas() -> None:
    import subprocess
    import sys

    import heligear

    quick = {"solver.transient_mesh_periods": 20, "solver.recorded_mesh_periods": 16}
    studies = []
    # Numbers, failed runs (null metrics), text swept values, and ISO K_v
    # without a value in ok runs (the lumped form).
    config = heligear.load_config(ROOT / "configs" / "baseline.toml")
    for k, v in {**quick, "solver.divergence_limit_mm": 1e-3}.items():
        config.set(k, v)
    grid = {"pitch_error.scale": [0, 1, 5, 7, 2, 6, 8, 3, 9], "pitch_error.tolerance_of": ["pinion", "combined"]}
    studies.append(heligear.sweep(config, grid))
    lumped = heligear.load_config(ROOT / "configs" / "baseline-lumped.toml")
    for k, v in quick.items():
        lumped.set(k, v)
    studies.append(heligear.sweep(lumped, {"pitch_error.scale": [0, 3]}))
    # A continuation (its branch column).
    studies.append(heligear.sweep(heligear.load_config(ROOT / "configs" / "sdof-backlash.toml")))
    # No rows.
    studies.append(heligear.sweep(lumped, {"pitch_error.scale": [0, 3]}, cases=range(0, 0)))
    for s in studies:
        arrow = s.to_arrow()
        arrow.validate(full=True)
        expected = _table_of_python_values(s)
        assert arrow.schema.names == expected.schema.names
        assert arrow.schema.types == expected.schema.types
        # The fields differ in nullability and units only.
        assert arrow.equals(expected.cast(arrow.schema)), s
        for name in s.columns:
            assert arrow.column(name).null_count == expected.column(name).null_count, name
    # Nulls beyond the first byte of the validity bitmap, and in its last,
    # partly used byte (18 rows).
    failed = [i for i, st in enumerate(studies[0].status) if st != "ok"]
    assert len(studies[0]) == 18 and any(i >= 8 for i in failed) and any(i >= 16 for i in failed), failed
    rms = studies[0].to_arrow().column("torsional_rms_g")
    assert [i for i, v in enumerate(rms.to_pylist()) if v is None] == failed
    assert studies[1].to_arrow().column("kv_iso6336").null_count == 2
    assert "branch" in studies[2].columns
    # pyarrow's conversion of Python values imports pandas the first time
    # (0.2 to 0.3 s), which a Dask worker's first chunk would pay.
    code = (
        "import sys, heligear, pyarrow\n"
        f"c = heligear.load_config({str(ROOT / 'configs' / 'baseline-lumped.toml')!r})\n"
        "c.set('solver.transient_mesh_periods', 4); c.set('solver.recorded_mesh_periods', 4)\n"
        "t = heligear.sweep(c, {'pitch_error.scale': [0, 1]}).to_arrow()\n"
        "assert t.num_rows == 2\n"
        "print('pandas' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"
