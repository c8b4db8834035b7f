"""What the whole-process benchmarks share: running heligear and timing it,
the sweep grids, and the report they print and save."""

import json
import os
import subprocess
import sys
import time


def run(cmd, with_memory=False):
    """Wall-clock seconds of one run (and its peak resident set, kB, from
    `wait4`). Exits with the command's stderr if it fails."""
    t = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t
    err = p.stderr.read().decode(errors="replace")
    p.stderr.close()
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        sys.exit(f"failed ({code}): {' '.join(cmd)}\n{err}")
    return (dt, usage.ru_maxrss) if with_memory else dt


def grid(scales, speeds):
    """`--set` options sweeping the error scale and the speed."""
    return [
        "--set", "sweep.pitch_error.scale=[" + ",".join(str(s) for s in scales) + "]",
        "--set", "sweep.operating.speed_rpm=[" + ",".join(str(s) for s in speeds) + "]",
    ]


def report(work, name, title, results, rows):
    """Saves `results` as `<name>.json` in `work` and prints `rows` as a
    markdown table under `title`."""
    with open(os.path.join(work, f"{name}.json"), "w") as fh:
        json.dump(results, fh, indent=2)
    print(title)
    print("| measure | value |\n|---|---|")
    for k, v in rows:
        print(f"| {k} | {v} |")
