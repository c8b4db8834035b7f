"""Whole-process measurements of `heligear sweep`: what the case files cost,
start-up, 1 against 2 threads, and the peak memory of a large summary-only
sweep.

Every figure is the median of `--runs` wall-clock runs; full and
summary-only runs alternate so that a change in the machine's load touches
both. Peak memory is the largest resident set of the child processes
(`wait4`). Prints a markdown table and writes `cli.json` into `--work`.
"""

import argparse
import os
import shutil
import statistics

from common import grid, report, run


def sweep(args, out, extra):
    return [args.heligear, "sweep", args.config, "--out", out, "--force", *extra]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--heligear", required=True)
    ap.add_argument("--config", default="configs/baseline.toml")
    ap.add_argument("--work", required=True)
    ap.add_argument("--runs", type=int, default=9)
    ap.add_argument("--memory-cases", type=int, default=10_000)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    out = os.path.join(args.work, "cli-out")
    results = {}
    rows = []

    # 64 cases: 4 error scales x 16 speeds (1000 to 2500 rpm), as the
    # throughput benchmark.
    sweep64 = grid([1, 3, 5, 7], [1000 + 100 * i for i in range(16)])
    studies = [("the config's sweep", []), ("64-case sweep", sweep64)]
    for name, extra in studies:
        for jobs in (1, 2):
            full, summ = [], []
            for _ in range(args.runs):
                full.append(run(sweep(args, out, [*extra, "-j", str(jobs)])))
                summ.append(run(sweep(args, out, [*extra, "-j", str(jobs), "--summary-only"])))
            f, s = statistics.median(full), statistics.median(summ)
            share = (f - s) / f
            key = f"{name}, -j {jobs}"
            results[key] = {"full_s": f, "summary_only_s": s, "case_files_share": share}
            rows.append((f"{key}: full run / summary-only run", f"{f * 1e3:.1f} ms / {s * 1e3:.1f} ms"))
            rows.append((f"{key}: case files' share of the full run", f"{100 * share:.1f} %"))

    # Start-up and the sweep's own CSVs (summary, analysis, final states,
    # jumps, run.json): each grid again with no transient and one recorded
    # period (0.3 % of the integration) against the real summary-only run.
    # An upper bound: the per-case set-up (validation, model tables) counts
    # as start-up here.
    sweep1024 = grid([1, 3, 5, 7], [1000 + 5 * i for i in range(256)])
    tiny = ["--set", "solver.transient_mesh_periods=0", "--set", "solver.recorded_mesh_periods=1",
            "--summary-only"]
    for name, extra, n, runs in [("64-case", sweep64, 64, args.runs), ("1024-case", sweep1024, 1024, max(3, args.runs // 2))]:
        for jobs in (1, 2):
            j = ["-j", str(jobs)]
            real, short = [], []
            for _ in range(runs):
                real.append(run(sweep(args, out, [*extra, *j, "--summary-only"])))
                short.append(run(sweep(args, out, [*extra, *j, *tiny])))
            r, t0 = statistics.median(real), statistics.median(short)
            results[f"{name} summary-only, -j {jobs}"] = {"s": r, "startup_and_csv_s": t0, "share": t0 / r, "cases_per_s": n / r}
            rows.append((f"{name} summary-only sweep, -j {jobs}: run / start-up and summary CSVs",
                         f"{r * 1e3:.1f} ms / {t0 * 1e3:.1f} ms = {100 * t0 / r:.1f} %"))
        one = results[f"{name} summary-only, -j 1"]["s"]
        two = results[f"{name} summary-only, -j 2"]["s"]
        results[f"{name} threads"] = {"cases_per_s_1": n / one, "cases_per_s_2": n / two, "ratio": one / two}
        rows.append((f"{name} summary-only sweep, cases/s on 1 / 2 threads",
                     f"{n / one:.0f} / {n / two:.0f} (ratio {one / two:.2f})"))

    # Peak memory of a large summary-only sweep (the process, whole run).
    if args.memory_cases > 0:
        n_scales = 100
        n_speeds = (args.memory_cases + n_scales - 1) // n_scales
        scales = [round(0.1 * i, 1) for i in range(n_scales)]
        speeds = [1000 + i for i in range(n_speeds)]
        t, peak_kb = run(sweep(args, out, [*grid(scales, speeds), "--summary-only"]), with_memory=True)
        cases = n_scales * n_speeds
        results["memory"] = {"cases": cases, "peak_rss_kb": peak_kb, "wall_s": t}
        rows.append((f"peak memory, {cases}-case summary-only sweep ({t:.1f} s, 2 threads)",
                     f"{peak_kb / 1024:.0f} MB ({peak_kb / cases:.1f} kB per case)"))

    shutil.rmtree(out, ignore_errors=True)
    report(args.work, "cli", f"heligear sweep, whole process, median of {args.runs} runs ({args.config})",
           results, rows)


if __name__ == "__main__":
    main()
