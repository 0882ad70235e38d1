#!/usr/bin/env bash
# Builds the `egosphere` wheel (maturin, abi3 for CPython >= 3.10) and installs it into a venv
# with what its tests and the Dask example need (numpy, pandas, pytest, dask.distributed,
# matplotlib), then prints that venv's Python on the last line:
#
#   export SES_PY_PYTHON="$(bash crates/ses_py/install-dev.sh | tail -n 1)"
#   cargo test --release -p ses_py        # runs crates/ses_py/tests/python with pytest
#
# The venv lives at ${SES_PY_VENV:-/work/.venv-egosphere}; the wheel is built in the workspace's
# target directory (one target: the workspace crates it needs are the ones `cargo build` made)
# and kept in target/wheels. SES_PY_DEPS_ONLY=1 installs the Python packages only (.ci/run does
# that in the background while cargo builds, then runs this again for the wheel).
set -euo pipefail
cd "$(dirname "$0")"

VENV="${SES_PY_VENV:-/work/.venv-egosphere}"
PYTHON_BIN="${PYTHON:-python3}"
# Pinned, so that CI is reproducible; numpy 2 and pandas 3 are what a new user gets today.
PACKAGES=(
    "maturin==1.16.0"
    "numpy==2.4.6"
    "pandas==3.1.2"
    "pytest==9.2.0"
    "dask[distributed]==2026.11.0"
    "distributed==2026.11.0"
    "matplotlib==3.11.2"
)
STAMP="$VENV/.egosphere-deps"
WANT="${PACKAGES[*]}"

if [[ ! -x "$VENV/bin/python" ]]; then
    echo "creating venv at $VENV" >&2
    "$PYTHON_BIN" -m venv "$VENV"
fi
if [[ "$(cat "$STAMP" 2>/dev/null || true)" != "$WANT" ]]; then
    echo "installing ${PACKAGES[*]} into $VENV" >&2
    "$VENV/bin/python" -m pip install --quiet --upgrade pip >&2
    "$VENV/bin/python" -m pip install --quiet "${PACKAGES[@]}" >&2
    echo "$WANT" > "$STAMP"
fi

if [[ "${SES_PY_DEPS_ONLY:-0}" != "1" ]]; then
    target="$(cargo metadata --format-version 1 --no-deps | "$VENV/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
    wheels="$target/wheels"
    rm -f "$wheels"/egosphere-*.whl
    echo "building the egosphere wheel (maturin build --release) into $wheels" >&2
    "$VENV/bin/maturin" build --release --quiet --interpreter "$VENV/bin/python" --out "$wheels" >&2
    "$VENV/bin/python" -m pip install --quiet --force-reinstall --no-deps "$wheels"/egosphere-*.whl >&2
    "$VENV/bin/python" -c 'import egosphere; print("egosphere", egosphere.__version__, "installed from", egosphere.__file__)' >&2
fi
echo "$VENV/bin/python"
