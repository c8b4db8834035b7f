"""Run folders written by the heligear command line, read as data frames.

A folder of ``heligear sweep`` holds ``summary.csv`` and, unless the run was
``--summary-only``, the per-run tables: with ``--format parquet`` one dataset
each (``timeseries.parquet``, ``spectrum.parquet``, ``poincare.parquet``, a
``case`` column first), otherwise one CSV file per run under ``cases/``.
``read_run`` gives either kind the same shape: one long table per name, the
runs in summary order, with a ``case`` column.
"""

from __future__ import annotations

import csv
import importlib
import os
from pathlib import Path
from typing import Any, Optional, Sequence, Union

TABLES = ("summary", "timeseries", "spectrum", "poincare")
BACKENDS = ("pandas", "polars", "arrow")


def _import(module: str, what: str) -> Any:
    try:
        return importlib.import_module(module)
    except ImportError as e:
        extra = {"pyarrow": "heligear[arrow]", "polars": "heligear[polars]"}.get(module, module)
        raise ImportError(f"{what} needs {module} (pip install {extra}): {e}") from e


def _backend(backend: Optional[str]) -> str:
    if backend is not None:
        if backend not in BACKENDS:
            raise ValueError(f"backend {backend!r}: expected one of {', '.join(BACKENDS)}")
        return backend
    for name in BACKENDS:
        try:
            importlib.import_module("pyarrow" if name == "arrow" else name)
            return name
        except ImportError:
            continue
    raise ImportError(
        "heligear.read_run needs pandas, polars or pyarrow (pip install pandas, heligear[polars] or heligear[arrow])"
    )


def _run_names(folder: Path) -> list[str]:
    summary = folder / "summary.csv"
    with open(summary, newline="") as f:
        rows = csv.reader(f)
        next(rows, None)
        return [r[0] for r in rows if r]


def read_run(
    path: Union[str, "os.PathLike[str]"],
    table: str = "summary",
    *,
    backend: Optional[str] = None,
) -> Any:
    """One table of a run folder as a data frame.

    ``table`` is ``"summary"`` (one row per run, as ``summary.csv``) or one of
    the per-run tables ``"timeseries"``, ``"spectrum"``, ``"poincare"`` (all
    runs in summary order, a categorical ``case`` column first: a
    dictionary of the run names, as the Parquet datasets store it). ``backend`` is
    ``"pandas"``, ``"polars"`` or ``"arrow"`` (a ``pyarrow.Table``); by default
    the first of them that is installed. Parquet datasets are read when the
    folder has them, CSV files otherwise; numbers are the same doubles
    either way.

    Raises FileNotFoundError for a folder that is not a finished run, or
    that has no data for ``table`` (a ``--summary-only`` run), ValueError for
    an unknown table or backend, ImportError when the backend is missing.
    """
    folder = Path(path)
    if table not in TABLES:
        raise ValueError(f"table {table!r}: expected one of {', '.join(TABLES)}")
    if not (folder / "summary.csv").is_file():
        raise FileNotFoundError(f"{folder}: not a finished heligear run folder (no summary.csv)")
    kind = _backend(backend)
    dataset = folder / f"{table}.parquet"
    if dataset.is_file():
        return _read_parquet(dataset, kind)
    if table == "summary":
        return _read_csv([(None, folder / "summary.csv")], kind)
    files = [(name, folder / "cases" / name / f"{table}.csv") for name in _run_names(folder)]
    files = [(n, p) for n, p in files if p.is_file()]
    if not files:
        raise FileNotFoundError(f"{folder}: no {table} data (a --summary-only run, or no run finished)")
    return _read_csv(files, kind)


def _read_parquet(path: Path, kind: str) -> Any:
    if kind == "polars":
        return _import("polars", "reading Parquet into polars").read_parquet(path)
    table = _import("pyarrow.parquet", f"reading {path.name}").read_table(path)
    return table if kind == "arrow" else table.to_pandas()


def _read_csv(files: Sequence[tuple[Optional[str], Path]], kind: str) -> Any:
    """CSV files as one frame, each with its run's name in a first ``case``
    column when given; every float parsed to the nearest double."""
    if kind == "pandas":
        pd = _import("pandas", "heligear.read_run")
        # pandas before 3 parses floats to the nearest double only when asked.
        exact = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}
        frames = []
        for name, p in files:
            f = pd.read_csv(p, keep_default_na=False, na_values=[""], **exact)
            if name is not None:
                f.insert(0, "case", name)
            frames.append(f)
        out = pd.concat(frames, ignore_index=True)
        if "case" in out.columns and files[0][0] is not None:
            out["case"] = out["case"].astype("category")
        return out
    if kind == "polars":
        pl = _import("polars", "heligear.read_run")
        frames = []
        for name, p in files:
            f = pl.read_csv(p, infer_schema_length=None)
            if name is not None:
                f = f.insert_column(0, pl.lit(name).alias("case"))
            frames.append(f)
        out = pl.concat(frames)
        if files[0][0] is not None:
            out = out.with_columns(pl.col("case").cast(pl.Categorical))
        return out
    pa = _import("pyarrow", "heligear.read_run")
    pacsv = _import("pyarrow.csv", "heligear.read_run")
    tables = []
    for name, p in files:
        t = pacsv.read_csv(p)
        if name is not None:
            t = t.add_column(0, "case", pa.array([name] * t.num_rows, pa.string()))
        tables.append(t)
    out = pa.concat_tables(tables)
    if files[0][0] is not None:
        out = out.set_column(0, "case", out.column("case").dictionary_encode())
    return out
