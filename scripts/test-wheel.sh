#!/usr/bin/env bash
# The wheel and the sdist of scripts/build-wheels.sh, installed the way a user
# without Rust installs them:
#   bash scripts/build-wheels.sh && bash scripts/test-wheel.sh
#
# 1. the file names: one heligear wheel tagged cp39-abi3 and manylinux, one
#    sdist, in <cargo target dir>/wheels (target/wheels unless
#    CARGO_TARGET_DIR is set);
# 2. the wheel in a fresh virtual environment (<target>/wheel-test, made
#    anew each run) whose PATH holds no directory with cargo or rustc (checked:
#    `command -v cargo` and `command -v rustc` fail there), pip installing it
#    and numpy from PyPI as wheels only, then scripts/wheel_smoke.py run from
#    outside the source tree: the package must come from that environment and
#    load _heligear.abi3.so, and the baseline config cut to 20 + 16 mesh
#    periods must simulate to a finite, positive torsional_rms_g;
# 3. the same on the oldest and the newest other CPython 3.9+ found on the
#    machine (python3.X on PATH, /usr/bin, /usr/local/bin, pyenv's versions,
#    `uv python find`), or a note that there is none;
# 4. a wheel built from the sdist by pip (PEP 517, maturin from PyPI, Rust on
#    PATH), unpacked with fresh mtimes so that cargo compiles its sources
#    (checked), then installed into a fresh no-Rust environment and smoke-tested
#    the same way. Its cargo target dir is <target>/sdist-target, kept between
#    runs so that the crates.io dependencies compile once. Not the shared one:
#    the unpacked sdist has the repository's layout, so cargo files its
#    heligear-core and heligear-py under the repository's names, and a later
#    repository build would take sources edited before the sdist build as up
#    to date.
#
# Needs Rust, Python 3.9+ with venv, and the PyPI registry (numpy; maturin
# for the sdist build). PYTHON picks the main interpreter (python3).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

step() { printf '\n==> %s\n' "$*"; }
die() { echo "test-wheel: $*" >&2; exit 1; }

PYTHON=${PYTHON:-python3}
TARGET_DIR=$(cargo metadata --format-version 1 --no-deps |
  "$PYTHON" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
WHEELS="$TARGET_DIR/wheels"
WORK="$TARGET_DIR/wheel-test"
SDIST_TARGET="$TARGET_DIR/sdist-target"
SMOKE="$ROOT/scripts/wheel_smoke.py"
CONFIG="$ROOT/configs/baseline.toml"
PIP=(-m pip --disable-pip-version-check)
PYTHON_EXE=$("$PYTHON" -c 'import sys; print(sys.executable)')

step "wheel and sdist in $WHEELS"
shopt -s nullglob
wheels=("$WHEELS"/heligear-*.whl)
sdists=("$WHEELS"/heligear-*.tar.gz)
shopt -u nullglob
[ "${#wheels[@]}" -eq 1 ] ||
  die "expected one heligear wheel in $WHEELS (bash scripts/build-wheels.sh), found ${#wheels[@]}"
[ "${#sdists[@]}" -eq 1 ] ||
  die "expected one heligear sdist in $WHEELS (bash scripts/build-wheels.sh), found ${#sdists[@]}"
WHEEL=${wheels[0]}
SDIST=${sdists[0]}
case "$(basename "$WHEEL")" in
  *cp39-abi3*manylinux*) ;;
  *) die "$(basename "$WHEEL") is not a cp39-abi3 manylinux wheel" ;;
esac
basename "$WHEEL"
basename "$SDIST"

# PATH without the directories that hold cargo or rustc.
NORUST_PATH=
IFS=: read -r -a path_dirs <<<"$PATH"
for d in "${path_dirs[@]}"; do
  [ -n "$d" ] || continue
  if [ -e "$d/cargo" ] || [ -e "$d/rustc" ]; then
    continue
  fi
  NORUST_PATH=${NORUST_PATH:+$NORUST_PATH:}$d
done

# norust VENV COMMAND...: COMMAND with VENV's bin first on the no-Rust PATH.
norust() {
  local venv=$1
  shift
  env -u CARGO -u RUSTC -u RUSTUP_TOOLCHAIN -u PYTHONPATH -u PYTHONHOME \
    VIRTUAL_ENV="$venv" PATH="$venv/bin:$NORUST_PATH" "$@"
}

# install_and_smoke PYTHON VENV WHEEL: a fresh VENV from PYTHON without Rust,
# WHEEL and numpy installed as wheels, the smoke test run from $WORK.
install_and_smoke() {
  local py=$1 venv=$2 wheel=$3
  rm -rf "$venv"
  norust "$venv" "$py" -m venv "$venv"
  if norust "$venv" sh -c 'command -v cargo || command -v rustc'; then
    die "cargo or rustc is still on the PATH of $venv"
  fi
  echo "cargo, rustc: not on PATH"
  norust "$venv" "$venv/bin/python" "${PIP[@]}" install --quiet --only-binary :all: "$wheel"
  (cd "$WORK" && norust "$venv" "$venv/bin/python" -I "$SMOKE" "$CONFIG")
}

rm -rf "$WORK"
mkdir -p "$WORK"

step "wheel on $PYTHON_EXE in a fresh venv without cargo or rustc"
install_and_smoke "$PYTHON_EXE" "$WORK/venv-main" "$WHEEL"

# The other CPython 3.9+ interpreters: for each minor version, the first
# candidate that runs, is CPython with the GIL (abi3 wheels do not serve the
# free-threaded build), and has venv and ensurepip.
main_minor=$("$PYTHON_EXE" -c 'import sys; print(sys.version_info[1])')
declare -A found=()
PYENV_ROOT=${PYENV_ROOT:-$(pyenv root 2>/dev/null || true)}
for minor in $(seq 9 30); do
  candidates=()
  if c=$(command -v "python3.$minor" 2>/dev/null); then candidates+=("$c"); fi
  candidates+=("/usr/bin/python3.$minor" "/usr/local/bin/python3.$minor")
  if [ -n "$PYENV_ROOT" ]; then
    for c in "$PYENV_ROOT"/versions/3."$minor".*/bin/python3."$minor"; do candidates+=("$c"); done
  fi
  if command -v uv >/dev/null 2>&1 && c=$(uv python find "3.$minor" 2>/dev/null); then
    candidates+=("$c")
  fi
  for c in "${candidates[@]}"; do
    [ -x "$c" ] || continue
    if v=$("$c" -c 'import sys, sysconfig, venv, ensurepip
assert sys.implementation.name == "cpython"
assert not sysconfig.get_config_var("Py_GIL_DISABLED")
print(sys.version_info[1])' 2>/dev/null) && [ "$v" = "$minor" ]; then
      found[$minor]=$c
      break
    fi
  done
done
others=()
for minor in $(printf '%s\n' "${!found[@]}" | sort -n); do
  [ "$minor" = "$main_minor" ] || others+=("$minor")
done
echo "CPython 3.9+ found: $(for m in $(printf '%s\n' "${!found[@]}" | sort -n); do printf '3.%s ' "$m"; done)"
if [ "${#others[@]}" -eq 0 ]; then
  step "wheel on other CPython versions: skipped, none besides 3.$main_minor found"
else
  extra=("${others[0]}")
  last=${others[${#others[@]}-1]}
  [ "$last" = "${others[0]}" ] || extra+=("$last")
  for minor in "${extra[@]}"; do
    step "wheel on CPython 3.$minor (${found[$minor]}) in a fresh venv without cargo or rustc"
    install_and_smoke "${found[$minor]}" "$WORK/venv-3.$minor" "$WHEEL"
  done
fi

step "wheel from the sdist: pip wheel on it, unpacked with fresh mtimes (CARGO_TARGET_DIR=$SDIST_TARGET)"
SRC="$WORK/sdist-src"
mkdir -p "$SRC" "$WORK/sdist-wheel"
# -m: maturin stamps the sdist's files with a fixed 2006 date, older than any
# build in the target dir, which cargo would take as up to date.
tar -xmzf "$SDIST" -C "$SRC"
src_dirs=("$SRC"/*/)
[ "${#src_dirs[@]}" -eq 1 ] || die "the sdist unpacks to ${#src_dirs[@]} folders, not one"
BUILD_VENV="$WORK/venv-sdist"
rm -rf "$BUILD_VENV"
"$PYTHON_EXE" -m venv "$BUILD_VENV"
stamp="$WORK/sdist-build.start"
touch "$stamp"
# The sdist's check is that it holds every source and builds a working
# wheel; the speed of the code is the main wheel's. So its release profile is
# lightened (no LTO, 16 codegen units, opt-level 1: a fraction of the main
# wheel's compile on 2 cores). The results are the same to the bit: no
# optimisation level reorders floating-point arithmetic.
if ! CARGO_TARGET_DIR="$SDIST_TARGET" CARGO_PROFILE_RELEASE_LTO=false \
  CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 CARGO_PROFILE_RELEASE_OPT_LEVEL=1 \
  "$BUILD_VENV/bin/python" "${PIP[@]}" wheel --verbose --no-deps \
  --wheel-dir "$WORK/sdist-wheel" "${src_dirs[0]}" >"$WORK/sdist-build.log" 2>&1; then
  tail -n 40 "$WORK/sdist-build.log" >&2
  die "pip wheel on the sdist failed (log: $WORK/sdist-build.log)"
fi
grep -E '^ *(Compiling heligear|Finished)' "$WORK/sdist-build.log" | sed 's/^ */  /' || true
echo "  $(grep -c '^ *Compiling ' "$WORK/sdist-build.log" || true) crates compiled (log: $WORK/sdist-build.log)"
# Really compiled: heligear-core's library and the extension are newer than the start.
[ -n "$(find "$SDIST_TARGET/release/deps" -name 'libheligear_core-*.rlib' -newer "$stamp")" ] ||
  die "heligear-core was not compiled from the sdist"
[ "$SDIST_TARGET/release/lib_heligear.so" -nt "$stamp" ] ||
  die "the extension was not compiled from the sdist"
sdist_wheels=("$WORK"/sdist-wheel/heligear-*.whl)
[ "${#sdist_wheels[@]}" -eq 1 ] || die "pip wheel left ${#sdist_wheels[@]} heligear wheels"
case "$(basename "${sdist_wheels[0]}")" in
  *cp39-abi3*) basename "${sdist_wheels[0]}" ;;
  *) die "$(basename "${sdist_wheels[0]}") is not a cp39-abi3 wheel" ;;
esac

step "wheel from the sdist in a fresh venv without cargo or rustc"
install_and_smoke "$PYTHON_EXE" "$BUILD_VENV" "${sdist_wheels[0]}"

step "wheel checks passed (${SECONDS} s)"
