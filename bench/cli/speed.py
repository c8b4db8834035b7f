"""The README's main command at full speed, and two threads against one.

A 1024-case summary-only sweep (128 speeds x 8 pitch-error scales of
configs/baseline-lumped.toml) run as a user runs it: `cargo run -q --` (the
dev profile), the dev binary itself, and the release binary, alternating,
on 2 threads; then the release binary on 1 and on 2 threads, alternating.
Medians and fastest of `--runs` runs. Prints a markdown table.

    python3 bench/cli/speed.py [--runs 7]
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def sweep_args(out, jobs):
    scales = "sweep.pitch_error.scale=[" + ",".join(str(s) for s in [0, 1, 3, 5, 7, 9, 11, 13]) + "]"
    speeds = "sweep.operating.speed_rpm=[" + ",".join(str(1000 + 10 * i) for i in range(128)) + "]"
    return ["sweep", "configs/baseline-lumped.toml", "--set", scales, "--set", speeds,
            "--summary-only", "-j", str(jobs), "--out", out, "--force"]


def timed(cmd):
    t = time.perf_counter()
    p = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr.decode(errors='replace')}")
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    for profile in ([], ["--release"]):
        subprocess.run(["cargo", "build", "-q", "-p", "heligear-cli", *profile], cwd=ROOT, check=True)
    dev, rel = os.path.join(target, "debug", "heligear"), os.path.join(target, "release", "heligear")
    out = os.path.join(target, "bench-results", "speed-out")
    fronts = {
        "cargo run -q -- (dev profile)": ["cargo", "run", "-q", "--"],
        "target/debug/heligear": [dev],
        "target/release/heligear": [rel],
    }
    times = {k: [] for k in fronts}
    for _ in range(args.runs):
        for k, c in fronts.items():
            times[k].append(timed(c + sweep_args(out, 2)))
    threads = {1: [], 2: []}
    for _ in range(args.runs):
        for j in (1, 2):
            threads[j].append(timed([rel] + sweep_args(out, j)))
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med["target/release/heligear"]
    print(f"1024-case summary-only sweep, medians (fastest) of {args.runs} alternating runs")
    print("| run | wall time | / release |\n|---|---|---|")
    for k, v in times.items():
        print(f"| {k}, 2 threads | {med[k]:.3f} s ({min(v):.3f} s) | {med[k] / base:.2f} |")
    one, two = statistics.median(threads[1]), statistics.median(threads[2])
    pairs = statistics.median([a / b for a, b in zip(threads[1], threads[2])])
    print(f"| release, 1 thread | {one:.3f} s ({min(threads[1]):.3f} s) | |")
    print(f"| release, 2 threads | {two:.3f} s ({min(threads[2]):.3f} s) | |")
    print(f"| 2 threads / 1 thread, cases per second | {one / two:.2f} (median of pair ratios {pairs:.2f}; {1024 / one:.0f} and {1024 / two:.0f} cases/s) | |")


if __name__ == "__main__":
    main()
