#!/usr/bin/env bash
# Installs the Python client of `ses serve` for the example and its test: a venv (outside the
# repo) with eclipse-zenoh==1.10.2, the same version as the service's zenoh crate (the wire
# protocol follows the release).
#
#   export SES_ZENOH_PYTHON="$(bash examples/install-python.sh | tail -n 1)"
#
# The venv lives at ${SES_ZENOH_VENV:-/work/.venv-zenoh}; about 20 MB from PyPI. Rerunning is
# cheap: an existing venv with the right version is kept.
set -euo pipefail

ZENOH_VERSION="1.10.2"
VENV="${SES_ZENOH_VENV:-/work/.venv-zenoh}"
PYTHON_BIN="${PYTHON:-python3}"

if [[ ! -x "$VENV/bin/python" ]]; then
    echo "creating venv at $VENV" >&2
    "$PYTHON_BIN" -m venv "$VENV"
fi

installed="$("$VENV/bin/python" -c 'import importlib.metadata as m; print(m.version("eclipse-zenoh"))' 2>/dev/null || true)"
if [[ "$installed" != "$ZENOH_VERSION" ]]; then
    echo "installing eclipse-zenoh==$ZENOH_VERSION into $VENV" >&2
    "$VENV/bin/python" -m pip install --quiet --upgrade pip >&2
    "$VENV/bin/python" -m pip install --quiet "eclipse-zenoh==$ZENOH_VERSION" >&2
fi

echo "eclipse-zenoh $ZENOH_VERSION ready; run the example's test with" >&2
echo "  SES_ZENOH_PYTHON=$VENV/bin/python cargo test -p ses_cli --release --test serve" >&2
echo "$VENV/bin/python"
