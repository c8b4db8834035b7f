"""The memory guard: a run that needs more memory than the process can get
raises MemoryLimitError (a MemoryError and a HeligearError) before it
allocates, instead of aborting the interpreter."""

import subprocess
import sys
import textwrap

import pytest

import heligear
from conftest import BASELINE

LIMITED = textwrap.dedent(
    """
    import resource, sys
    import heligear

    # An address-space limit of 1.5 GB above what the interpreter already maps.
    with open("/proc/self/status") as f:
        vm = next(int(l.split()[1]) * 1024 for l in f if l.startswith("VmSize:"))
    limit = vm + 1_500_000_000
    resource.setrlimit(resource.RLIMIT_AS, (limit, resource.RLIM_INFINITY))

    config = heligear.load_config(sys.argv[1])
    config.set("solver.recorded_mesh_periods", 1_000_000)
    try:
        heligear.simulate(config)
    except heligear.MemoryLimitError as e:
        assert isinstance(e, MemoryError) and isinstance(e, heligear.HeligearError)
        assert e.needed > 2e10 and e.available < 1.6e9, (e.needed, e.available)
        print("raised:", e)
    else:
        raise SystemExit("no MemoryLimitError")
    # The interpreter goes on: a small run still works under the same limit.
    small = heligear.load_config(sys.argv[1])
    small.set("solver.recorded_mesh_periods", 16)
    small.set("solver.transient_mesh_periods", 20)
    r = heligear.simulate(small)
    print("small run:", r.summary["torsional_rms_g"])
    """
)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS and /proc are Linux's")
def test_a_record_beyond_the_address_space_limit_raises_memory_limit_error() -> None:
    # 1,000,000 recorded mesh periods of 256 steps: about 30 GB of record and
    # spectra, against 1.5 GB of address space left.
    out = subprocess.run(
        [sys.executable, "-c", LIMITED, str(BASELINE)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "raised:" in out.stdout and "small run:" in out.stdout, out.stdout
    assert "ulimit -v" in out.stdout, out.stdout
    assert "GB of memory at its peak" in out.stdout, out.stdout


def test_memory_limit_error_is_a_memory_error_and_a_heligear_error() -> None:
    assert issubclass(heligear.MemoryLimitError, MemoryError)
    assert issubclass(heligear.MemoryLimitError, heligear.HeligearError)
    assert heligear.MemoryLimitError.__module__ == "heligear"


def test_a_sweep_keeping_every_result_counts_every_record() -> None:
    # keep_results=True keeps each case's record to the end, so 1000 cases
    # of 40,000 mesh periods are refused before any runs, where the summary
    # path (keep_results=False) would need almost nothing.
    config = heligear.load_config(BASELINE)
    config.set("solver.recorded_mesh_periods", 40_000)
    with pytest.raises(heligear.MemoryLimitError, match="1000 records kept"):
        heligear.sweep(config, {"pitch_error.scale": list(range(1000))}, keep_results=True)
