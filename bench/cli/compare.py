"""Two heligear binaries side by side: the same sweeps, alternating, and
their results compared byte for byte.

    python3 bench/cli/compare.py OLD NEW [--runs 5] [--cases 1024]

Runs a summary-only sweep of configs/baseline-lumped.toml (speeds x 8
pitch-error scales, --cases of them) on 1 and on 2 threads, OLD and NEW
alternating, and prints the median and fastest wall time of each and their
ratio, NEW / OLD. The summary.csv of every run must be the same bytes as
OLD's first (the binaries may differ in speed, never in results).
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def sweep_args(cases, out, jobs):
    scales = [0, 1, 3, 5, 7, 9, 11, 13]
    speeds = [1000 + 10 * i for i in range(max(1, cases // len(scales)))]
    return ["sweep", "configs/baseline-lumped.toml",
            "--set", "sweep.pitch_error.scale=[" + ",".join(map(str, scales)) + "]",
            "--set", "sweep.operating.speed_rpm=[" + ",".join(map(str, speeds)) + "]",
            "--summary-only", "-j", str(jobs), "--out", out, "--force", "--progress", "off"]


def run(binary, cases, out, jobs):
    t = time.perf_counter()
    p = subprocess.run([binary, *sweep_args(cases, out, jobs)], cwd=ROOT,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if p.returncode != 0:
        sys.exit(f"{binary} failed:\n{p.stderr.decode(errors='replace')}")
    wall = time.perf_counter() - t
    with open(os.path.join(out, "summary.csv"), "rb") as f:
        return wall, f.read()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--cases", type=int, default=1024)
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="heligear-compare-")
    print(f"{args.cases}-case summary-only sweep, {args.runs} alternating runs each")
    print("| threads | old median (fastest), s | new median (fastest), s | new / old (medians) |")
    print("|---|---|---|---|")
    reference = None
    for jobs in (1, 2):
        walls = {"old": [], "new": []}
        for _ in range(args.runs):
            for name in ("old", "new"):
                wall, summary = run(getattr(args, name), args.cases, os.path.join(work, name), jobs)
                if reference is None:
                    reference = summary
                if summary != reference:
                    sys.exit(f"{name} on {jobs} threads: summary.csv differs from old's")
                walls[name].append(wall)
        o, n = statistics.median(walls["old"]), statistics.median(walls["new"])
        print(f"| {jobs} | {o:.3f} ({min(walls['old']):.3f}) | {n:.3f} ({min(walls['new']):.3f}) | {n / o:.3f} |")
    print("summary.csv identical in every run")


if __name__ == "__main__":
    main()
