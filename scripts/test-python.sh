#!/usr/bin/env bash
# The Python package of heligear, built and tested the way a user installs it:
#   bash scripts/test-python.sh
#
# 1. a virtual environment in <cargo target dir>/py-venv (target/py-venv
#    unless CARGO_TARGET_DIR is set), created once and reused, with numpy,
#    pytest, mypy, maturin, pandas and matplotlib installed into it, and
#    pyarrow, duckdb and polars for the tests that read run folders;
# 2. clippy and rustdoc (warnings denied) on the binding crate, and the CLI
#    (`cargo build -p heligear-cli`), which the tests compare against through
#    HELIGEAR_BIN;
# 3. the wheel: `pip wheel ./crates/heligear-py`, the same PEP 517 build that
#    `pip install ./crates/heligear-py` runs (maturin, release profile), kept
#    in <target>/wheels, then installed from there into the venv;
# 4. pytest on crates/heligear-py/tests (no tests collected is a failure);
# 5. mypy.stubtest on the extension module, `mypy --strict` on
#    examples/paper_sweep.py;
# 6. examples/paper_sweep.py run headless (MPLBACKEND=Agg).
#
# Needs Rust, Python 3.9+ with venv, and the PyPI registry for the venv's
# packages and the build's maturin. PYTHON picks the interpreter (python3).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

step() { printf '\n==> %s\n' "$*"; }

PYTHON=${PYTHON:-python3}
TARGET_DIR=$(cargo metadata --format-version 1 --no-deps |
  "$PYTHON" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
VENV="$TARGET_DIR/py-venv"
WHEELS="$TARGET_DIR/wheels"

step "virtual environment $VENV"
if ! "$VENV/bin/python" -c 'import sys' 2>/dev/null; then
  rm -rf "$VENV"
  "$PYTHON" -m venv "$VENV"
fi
VPY="$VENV/bin/python"
"$VPY" -m pip install --quiet --disable-pip-version-check --upgrade pip
"$VPY" -m pip install --quiet --disable-pip-version-check numpy pytest mypy maturin pandas matplotlib
# Readers of the Parquet run folders, for their tests only (not wheel requirements).
"$VPY" -m pip install --quiet --disable-pip-version-check pyarrow duckdb polars

# test-all.sh lints and documents the other crates; the binding crate here.
step "cargo clippy -p heligear-py (warnings denied), cargo doc -p heligear-py"
cargo clippy -p heligear-py --no-deps --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc -p heligear-py --no-deps

step "cargo build -p heligear-cli"
cargo build -p heligear-cli
export HELIGEAR_BIN="$TARGET_DIR/debug/heligear"
export HELIGEAR_REQUIRE_CLI=1
"$HELIGEAR_BIN" --version

step "wheel: pip wheel ./crates/heligear-py (maturin, release) into $WHEELS"
mkdir -p "$WHEELS"
rm -f "$WHEELS"/heligear-*.whl
"$VPY" -m pip wheel --quiet --disable-pip-version-check --no-deps --wheel-dir "$WHEELS" ./crates/heligear-py
WHEEL=$(ls "$WHEELS"/heligear-*.whl)
ls -l "$WHEEL"
"$VPY" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps "$WHEEL"

export MYPY_CACHE_DIR="$TARGET_DIR/mypy-cache"
export MPLBACKEND=Agg

step "pytest crates/heligear-py/tests"
set +e
"$VPY" -m pytest -p no:cacheprovider crates/heligear-py/tests
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests" >&2
  exit 1
fi
[ "$rc" -eq 0 ] || exit "$rc"

# Checks run from outside the source tree, so that they see the installed
# package and not crates/heligear-py/python.
step "mypy.stubtest heligear (and its extension module)"
(cd "$TARGET_DIR" && "$VPY" -m mypy.stubtest heligear)

step "mypy --strict examples/paper_sweep.py"
(cd "$TARGET_DIR" && "$VPY" -m mypy --strict "$ROOT/examples/paper_sweep.py")

step "examples/paper_sweep.py (headless)"
(cd "$TARGET_DIR" && "$VPY" "$ROOT/examples/paper_sweep.py" --plot "$TARGET_DIR/paper_sweep.png")

step "Python checks passed"
