"""CSV against Parquet for full-output sweeps, and a 10,000-case sweep
written to one Parquet dataset.

1. The 64-case full-output sweep of the baseline pair (4 error scales x 16
   speeds), CSV and Parquet runs alternating, on 1 and 2 threads: wall
   time, and from each run's `run.json` (`case_data_time_s`) the
   thread-seconds spent forming the case tables (the spectra's FFTs) and
   writing them (encoding, files, making them final), as shares of the
   run's thread-seconds (wall time x threads). Bytes of case data per case.
2. A sweep of `--dataset-cases` cases (default 10,000) with every case's
   time series, spectra and Poincare section written to one dataset per
   table: wall time, peak resident set (`wait4`), dataset sizes.

Prints a markdown table and writes `formats.json` into `--work`.
"""

import argparse
import json
import os
import shutil
import statistics

from common import grid, report, run


def case_bytes(out, fmt):
    if fmt == "parquet":
        files = [os.path.join(out, f"{t}.parquet") for t in ("timeseries", "spectrum", "poincare")]
    else:
        files = []
        for root, _, names in os.walk(os.path.join(out, "cases")):
            files.extend(os.path.join(root, n) for n in names)
    return sum(os.path.getsize(f) for f in files)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--heligear", required=True)
    ap.add_argument("--config", default="configs/baseline.toml")
    ap.add_argument("--work", required=True)
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--dataset-cases", type=int, default=10_000)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    results, rows = {}, []

    sweep64 = grid([1, 3, 6, 9], [1000 + 100 * i for i in range(16)])
    for jobs in (1, 2):
        seen = {"csv": [], "parquet": []}
        for _ in range(args.runs):
            for fmt in ("csv", "parquet"):
                out = os.path.join(args.work, f"formats-{fmt}")
                run([args.heligear, "sweep", args.config, "--out", out, "--force",
                     "--format", fmt, "-j", str(jobs), *sweep64])
                info = json.load(open(os.path.join(out, "run.json")))
                wall = info["wall_time_s"]
                t = info["case_data_time_s"]
                busy = wall * info["threads"]
                seen[fmt].append((wall, t["writing"] / busy, t["tables"] / busy, case_bytes(out, fmt)))
        for fmt, runs in seen.items():
            wall = statistics.median(r[0] for r in runs)
            writing = statistics.median(r[1] for r in runs)
            tables = statistics.median(r[2] for r in runs)
            per_case = runs[-1][3] / 64
            results[f"{fmt}, -j {jobs}"] = {"wall_s": wall, "writing_share": writing,
                                             "tables_share": tables, "bytes_per_case": per_case,
                                             "writing_shares": [r[1] for r in runs]}
            rows.append((f"64-case full sweep, {fmt}, -j {jobs}: wall / writing / forming the tables",
                         f"{wall * 1e3:.0f} ms / {100 * writing:.1f} % "
                         f"(range {100 * min(r[1] for r in runs):.1f} to {100 * max(r[1] for r in runs):.1f}) / {100 * tables:.1f} %"))
        rows.append((f"case data per case, CSV / Parquet",
                     f"{results['csv, -j 1']['bytes_per_case'] / 1e6:.3f} MB / {results['parquet, -j 1']['bytes_per_case'] / 1e6:.3f} MB"))
    for fmt in ("csv", "parquet"):
        shutil.rmtree(os.path.join(args.work, f"formats-{fmt}"), ignore_errors=True)

    if args.dataset_cases > 0:
        n_scales = 100
        n_speeds = (args.dataset_cases + n_scales - 1) // n_scales
        scales = [round(0.1 * i, 1) for i in range(n_scales)]
        speeds = [1000 + i for i in range(n_speeds)]
        out = os.path.join(args.work, "formats-dataset")
        wall, peak_kb = run([args.heligear, "sweep", args.config, "--out", out, "--force",
                             "--format", "parquet", *grid(scales, speeds)], with_memory=True)
        cases = n_scales * n_speeds
        sizes = {t: os.path.getsize(os.path.join(out, f"{t}.parquet")) for t in ("timeseries", "spectrum", "poincare")}
        info = json.load(open(os.path.join(out, "run.json")))
        t = info["case_data_time_s"]
        busy = info["wall_time_s"] * info["threads"]
        results["dataset"] = {"cases": cases, "wall_s": wall, "peak_rss_kb": peak_kb, "bytes": sizes,
                              "writing_share": t["writing"] / busy, "threads": info["threads"]}
        rows.append((f"{cases}-case full sweep to one dataset, {info['threads']} threads: wall / peak memory",
                     f"{wall:.1f} s ({cases / wall:.0f} cases/s) / {peak_kb / 1024:.0f} MB"))
        rows.append((f"{cases}-case datasets: timeseries / spectrum / poincare",
                     " / ".join(f"{sizes[k] / 1e9:.2f} GB" for k in ("timeseries", "spectrum", "poincare"))
                     + f"; writing {100 * t['writing'] / busy:.1f} % of the run"))
        shutil.rmtree(out, ignore_errors=True)

    report(args.work, "formats",
           f"heligear sweep, CSV against Parquet, medians of {args.runs} alternating runs ({args.config})",
           results, rows)


if __name__ == "__main__":
    main()
