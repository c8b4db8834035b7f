#!/usr/bin/env bash
# The Python package of heligear, built and tested the way a user installs it:
#   bash scripts/test-python.sh
#
# 1. a virtual environment in <cargo target dir>/py-venv (target/py-venv
#    unless CARGO_TARGET_DIR is set), created once and reused, with numpy,
#    pytest, mypy, pandas and matplotlib installed into it, pyarrow,
#    duckdb and polars for the tests that read run folders, and
#    dask[distributed] for the tests of heligear.distributed (required:
#    HELIGEAR_REQUIRE_DASK=1, so that they fail rather than skip);
# 2. clippy and rustdoc (warnings denied) on the binding crate, and the CLI
#    (built as `cargo test` builds it), which the tests compare against through
#    HELIGEAR_BIN;
# 3. the wheel and the sdist: scripts/build-wheels.sh (maturin and zig
#    installed into the venv; the release abi3 wheel, manylinux_2_17, checked
#    by maturin's auditwheel, and the sdist, into <target>/wheels), the wheel
#    then installed into the venv, so that the tests run against the file
#    users install;
# 4. pytest on crates/heligear-py/tests (no tests collected is a failure);
# 5. mypy.stubtest on the extension module, `mypy --strict` on
#    examples/paper_sweep.py;
# 6. examples/paper_sweep.py run headless (MPLBACKEND=Agg);
# 7. scripts/test-wheel.sh: the wheel installed and smoke-tested in fresh
#    environments without cargo or rustc (this interpreter, and the oldest and
#    newest other CPython 3.9+ on the machine), and a wheel built by pip from
#    the sdist, installed and smoke-tested the same way.
#
# Needs Rust, Python 3.9+ with venv, and the PyPI registry for the venv's
# packages, maturin and ziglang. PYTHON picks the interpreter (python3).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

step() { printf '\n==> %s\n' "$*"; }

PYTHON=${PYTHON:-python3}
export PYTHON   # for build-wheels.sh and test-wheel.sh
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
"$VPY" -m pip install --quiet --disable-pip-version-check numpy pytest mypy pandas matplotlib
# Readers of the Parquet run folders, for their tests only (not wheel requirements).
"$VPY" -m pip install --quiet --disable-pip-version-check pyarrow duckdb polars
# heligear[dask]'s own requirement, for the tests of heligear.distributed.
"$VPY" -m pip install --quiet --disable-pip-version-check "dask[distributed]"
export HELIGEAR_REQUIRE_DASK=1

# test-all.sh lints and documents the other crates; the binding crate here.
step "cargo clippy -p heligear-py (warnings denied), cargo doc -p heligear-py"
cargo clippy -p heligear-py --no-deps --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc -p heligear-py --no-deps

# The CLI built as `cargo test` of scripts/test-all.sh builds it (the test
# profile, the workspace's features with its dev-dependencies): after that
# run nothing is built again, where `cargo build -p heligear-cli` would build
# the core and the CLI anew with other settings (4.6 minutes on 2 cores).
step "cargo test --workspace --exclude heligear-py --no-run (the CLI)"
cargo test --workspace --exclude heligear-py --no-run
export HELIGEAR_BIN="$TARGET_DIR/debug/heligear"
export HELIGEAR_REQUIRE_CLI=1
"$HELIGEAR_BIN" --version

step "wheel and sdist: bash scripts/build-wheels.sh"
bash scripts/build-wheels.sh
WHEEL=$(ls "$WHEELS"/heligear-*.whl)
step "wheel installed into $VENV"
"$VPY" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps "$WHEEL"
echo "installed $(basename "$WHEEL")"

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

step "wheel and sdist installed without Rust: bash scripts/test-wheel.sh"
bash scripts/test-wheel.sh

step "Python checks passed"
