"""A summary-only Monte Carlo study on a Dask LocalCluster: 1 worker against 2.

    python bench/dask/monte_carlo.py                 # 10,000 samples, 5 rounds
    python bench/dask/monte_carlo.py --samples 2000 --rounds 1

Needs heligear with its dask extra (pip install heligear[dask]) in the
running interpreter. Each measurement runs in a fresh process (so that no
study built by an earlier run is reused), and the 1- and 2-worker runs
alternate, so that a change in the machine's load falls on both (the
ratio is also given per round: its 1-worker run against the 2-worker run
right after it). A
LocalCluster of W worker processes with one thread each is started and
warmed up before the clock starts, as a cluster that has run a task before
is: heligear.distributed and pyarrow (which a chunk's table is made with)
imported on every worker, and pyarrow on the client (which assembles the
Sweep from the chunks' tables). Importing pyarrow takes about 0.4 s of CPU
per process, which two workers and the client would otherwise spend on the
run's two vCPUs. The
run is `heligear.distributed.monte_carlo(config, samples=N)` at the default
chunk size, from the call to the Sweep in hand.

Per run it prints the wall time, the chunk size and count, the sum of the
chunks' compute times (Dask's task stream) and the overhead: wall time
minus that sum divided by the workers, the time the cluster spent not
computing chunks (planning and validating the study on the client,
scheduling, transfers, assembling the Sweep, a worker idle at the end while
the other finishes its last chunk: printed apart as how far apart the
workers' last chunks ended).
The local `heligear.sweep(config, jobs=1)` of the same study is run once
for reference, and every run's to_csv() is checked against it; each round
also runs the local sweep on 1 and on 2 threads, which shows how the
machine itself scales from one core to two in the same sitting.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "configs" / "monte-carlo.toml"


def one(workers: int, samples: int) -> dict[str, Any]:
    """One measurement in this process: `workers` 0 or less is the local
    sweep on -workers threads (0: one)."""
    import heligear

    config = heligear.load_config(CONFIG)
    config.set("monte_carlo.samples", samples)
    if workers <= 0:
        t = time.perf_counter()
        s = heligear.sweep(config, jobs=max(1, -workers))
        wall = time.perf_counter() - t
        return {"workers": 0, "wall": wall, "sha": hashlib.sha256(s.to_csv().encode()).hexdigest()}

    import heligear.distributed as hd
    from distributed import Client, LocalCluster, get_task_stream

    with LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, Client(cluster) as client:
        client.wait_for_workers(workers)
        client.run(lambda: __import__("heligear.distributed") and __import__("pyarrow") and None)
        __import__("pyarrow")
        with get_task_stream(client) as ts:
            t = time.perf_counter()
            t_epoch = time.time()
            s = hd.monte_carlo(config, samples=samples, client=client)
            wall = time.perf_counter() - t
            end_epoch = time.time()
        chunks = [rec for rec in ts.data if str(rec["key"]).startswith("heligear-chunk")]
        compute = [
            sum(ss["stop"] - ss["start"] for ss in rec["startstops"] if ss["action"] == "compute")
            for rec in chunks
        ]
        # When each worker finished its last chunk: the spread is the time a
        # worker waited for the other at the end.
        last: dict[str, float] = {}
        for rec in chunks:
            for ss in rec["startstops"]:
                if ss["action"] == "compute":
                    w = str(rec["worker"])
                    last[w] = max(last.get(w, 0.0), ss["stop"])
        tail = max(last.values()) - min(last.values()) if last else 0.0
        starts = [
            ss["start"] for rec in chunks for ss in rec["startstops"] if ss["action"] == "compute"
        ]
        # From the call to the first chunk's start, and from the last
        # chunk's end to the Sweep in hand (gathering and assembly).
        first = min(starts) - t_epoch if starts else 0.0
        assembly = end_epoch - max(last.values()) if last else 0.0
    overhead = wall - sum(compute) / workers
    return {
        "workers": workers,
        "wall": wall,
        "chunks": len(compute),
        "chunk_cases": hd.default_chunk_cases(samples, workers, steps=_steps(config)),
        "tail_cases": len(hd.default_chunk_ranges(samples, workers, steps=_steps(config))[-2]),
        "compute": sum(compute),
        "overhead": overhead,
        "overhead_share": overhead / wall,
        "tail": tail,
        "first": first,
        "assembly": assembly,
        "sha": hashlib.sha256(s.to_csv().encode()).hexdigest(),
    }


def _steps(config: Any) -> int:
    from heligear._heligear import _plan

    return int(_plan(config)[4])


def machine() -> str:
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return f"{model}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, load {load:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--rounds", type=int, default=5, help="1- and 2-worker pairs, alternated")
    ap.add_argument("--one", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one is not None:
        print(json.dumps(one(args.one, args.samples)))
        return

    def run(workers: int) -> dict[str, Any]:
        out = subprocess.run(
            [sys.executable, __file__, "--one", str(workers), "--samples", str(args.samples)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        r: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
        return r

    print(f"machine: {machine()}")
    local = run(0)
    print(f"local heligear.sweep(jobs=1): {local['wall']:.2f} s")
    results: dict[int, list[dict[str, Any]]] = {1: [], 2: []}
    threads: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(args.rounds):
        for jobs in (1, 2):
            # The machine's own scaling in the same sitting: the local sweep
            # on 1 and 2 threads.
            threads[jobs].append(run(-jobs)["wall"])
        for w in (1, 2):
            r = run(w)
            results[w].append(r)
            same = "equal" if r["sha"] == local["sha"] else "DIFFERENT"
            print(
                f"{w} worker(s): {r['wall']:.2f} s wall, {r['chunks']} chunks of {r['chunk_cases']} cases "
                f"(the last ones {r['tail_cases']}), "
                f"compute {r['compute']:.2f} s, overhead {r['overhead']:.3f} s "
                f"({100 * r['overhead_share']:.1f} %; first chunk started after {r['first']:.2f} s, "
                f"workers' last chunks ended {r['tail']:.2f} s apart, the Sweep in hand {r['assembly']:.2f} s after the last), "
                f"to_csv {same} to the local sweep"
            )
    t1, t2 = statistics.median(threads[1]), statistics.median(threads[2])
    print(f"median local sweep: 1 thread {t1:.2f} s, 2 threads {t2:.2f} s, ratio {t1 / t2:.2f}x")
    one_w = statistics.median(r["wall"] for r in results[1])
    two_w = statistics.median(r["wall"] for r in results[2])
    print(f"median wall: 1 worker {one_w:.2f} s, 2 workers {two_w:.2f} s, ratio {one_w / two_w:.2f}x")
    # Each round's 1-worker run and the 2-worker run right after it: a
    # change in the host's load between rounds falls on both of a pair.
    pairs = [a["wall"] / b["wall"] for a, b in zip(results[1], results[2])]
    print(
        f"median of the rounds' ratios: {statistics.median(pairs):.2f}x "
        f"({', '.join(f'{p:.2f}' for p in pairs)})"
    )
    for w in (1, 2):
        share = statistics.median(r["overhead_share"] for r in results[w])
        print(f"median overhead, {w} worker(s): {100 * share:.1f} % of the run")


if __name__ == "__main__":
    main()
