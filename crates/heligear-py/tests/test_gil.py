"""The GIL is released for the whole of a simulation or sweep.

Shown without timing: a counter thread can only advance while the calling
thread is inside `simulate`/`sweep` if that call has released the GIL. The
switch interval is raised for the test so that the interpreter never takes
the GIL from a thread by force; the only way for the counter thread to run
while the main thread is inside the call is that the call let it go. The
counter thread hands the GIL back on every round (a short sleep) so that the
caller can take it again when the Rust side is done.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Iterator

import pytest

import heligear
from conftest import BASELINE


@pytest.fixture
def counter() -> Iterator[Callable[[], int]]:
    count = [0]
    stop = threading.Event()

    def run() -> None:
        while not stop.is_set():
            count[0] += 1
            time.sleep(0.0001)  # hands the GIL back voluntarily

    t = threading.Thread(target=run, daemon=True)
    t.start()
    while count[0] == 0:
        time.sleep(0.001)
    old = sys.getswitchinterval()
    sys.setswitchinterval(60.0)
    time.sleep(0.01)  # the counter thread's next wait for the GIL uses the long interval
    try:
        yield lambda: count[0]
    finally:
        sys.setswitchinterval(old)
        stop.set()
        t.join()


def long_config() -> heligear.Config:
    config = heligear.load_config(BASELINE)
    # About 100 times the baseline's 200 transient mesh periods.
    config.set("solver.transient_mesh_periods", 20000)
    return config


def test_counter_does_not_advance_while_python_holds_the_gil(counter: Callable[[], int]) -> None:
    # The control: a pure-Python busy loop keeps the GIL, so the count stays.
    before = counter()
    x = 0
    for i in range(3_000_000):
        x += i
    after = counter()
    assert after == before


def test_simulate_releases_the_gil(counter: Callable[[], int]) -> None:
    config = long_config()
    before = counter()
    result = heligear.simulate(config)
    after = counter()
    assert result.summary["status"] == "ok"
    assert after > before


def test_sweep_releases_the_gil(counter: Callable[[], int]) -> None:
    config = long_config()
    before = counter()
    s = heligear.sweep(config, {"pitch_error.scale": [0, 1, 3]}, jobs=2)
    after = counter()
    assert s.status == ["ok"] * 3
    assert after > before


INTERRUPTED = """
import sys
import heligear

config = heligear.load_config(sys.argv[1])
# About 5 * 10^8 RK4 steps in one case: tens of minutes uninterrupted.
config.set("solver.transient_mesh_periods", 2_000_000)
print("ready", flush=True)
try:
    heligear.{call}
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
else:
    print("finished", flush=True)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT is a POSIX signal")
@pytest.mark.parametrize(
    "call", ["simulate(config)", "sweep(config, {'pitch_error.scale': [1, 2, 3]}, jobs=1)"]
)
def test_ctrl_c_inside_one_long_case_raises_keyboard_interrupt(call: str) -> None:
    # One long case: the kernel checks the stop flag every mesh period, and
    # the caller checks Python's signals while it waits, so Ctrl-C raises
    # KeyboardInterrupt in the middle of the case instead of after it.
    # The timeout only guards the test run: the case itself would take far longer.
    code, out, _ = ctrl_c_after_ready(INTERRUPTED.replace("{call}", call), str(BASELINE), 120)
    assert out.strip() == "KeyboardInterrupt", out
    assert code == 0


PLANNING = """
import sys
import heligear

config = heligear.load_config(sys.argv[1])
config.set("monte_carlo.samples", 1_000_000)
print("ready", flush=True)
n = None
try:
    n = config.validate()
except KeyboardInterrupt:
    print("interrupted", flush=True)
print("returned" if n is not None else "done", flush=True)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT is a POSIX signal")
def test_ctrl_c_while_a_million_samples_are_planned_raises_inside_the_call() -> None:
    # Validating a 1,000,000-sample plan takes about a minute: Ctrl-C must
    # stop it from inside the call (validation reads the stop flag before
    # each block of 1024 cases). Before, the call ran to its end and the
    # signal was raised after it had returned, outside the try.
    from conftest import ROOT

    # The timeout only guards the test run.
    code, out, err = ctrl_c_after_ready(PLANNING, str(ROOT / "configs" / "monte-carlo.toml"), 300)
    assert out.split() == ["interrupted", "done"], out + err
    assert code == 0, out + err


def ctrl_c_after_ready(script: str, arg: str, timeout: float) -> tuple[int, str, str]:
    """Runs `script` with `arg` in a child Python, sends it SIGINT 0.5 s
    after it prints "ready", and returns its exit code, stdout and stderr."""
    import signal
    import subprocess

    p = subprocess.Popen(
        [sys.executable, "-c", script, arg],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # Python raises KeyboardInterrupt only when SIGINT starts at its
        # default; a runner started as a background job passes it ignored.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=timeout)
    return p.returncode, out, err
