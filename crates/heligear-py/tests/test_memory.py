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


PER_TOOTH = textwrap.dedent(
    """
    import resource, sys
    import heligear

    with open("/proc/self/status") as f:
        vm = next(int(l.split()[1]) * 1024 for l in f if l.startswith("VmSize:"))
    resource.setrlimit(resource.RLIMIT_AS, (vm + 1_500_000_000, resource.RLIM_INFINITY))

    # 997/991 teeth with random per-tooth deviations at 8192 steps per
    # mesh period: a hunting-tooth cycle of 988,027 mesh periods, and folds
    # over 997 and 991 mesh periods, whose tables need some 2.4 GB even on
    # the summary path.
    config = heligear.load_config(sys.argv[1])
    config.set("geometry.normal_module_mm", 1.0)
    config.set("pinion.teeth", 997)
    config.set("gear.teeth", 991)
    config.set("pitch_error.random", {"class": 6, "seed": 1})
    config.set("solver.transient_mesh_periods", 0)
    config.set("solver.steps_per_mesh_period", 8192)
    try:
        heligear.sweep(config, {"pitch_error.scale": [1.0, 2.0]})
    except heligear.MemoryLimitError as e:
        assert e.needed > 2e9, e.needed
        print("raised:", e)
    else:
        raise SystemExit("no MemoryLimitError")
    """
)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS and /proc are Linux's")
def test_a_hunting_tooth_cycle_beyond_the_memory_raises_memory_limit_error() -> None:
    # The summary path keeps no record, but the excitation, the kernel and
    # the folds over the shafts' revolutions grow with the cycle: counted,
    # they are refused before any allocation instead of aborting Python.
    out = subprocess.run(
        [sys.executable, "-c", PER_TOOTH, str(BASELINE)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "raised:" in out.stdout, out.stdout
