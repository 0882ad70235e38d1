#!/usr/bin/env bash
# Installs the Python read-back tools for the ses_rerun tests: a venv (outside the repo) with
# rerun-sdk==0.36.3, the same version as the Rust SDK that writes the recordings.
#
#   bash crates/ses_rerun/install-readback.sh
#   export SES_RERUN_PYTHON="$(bash crates/ses_rerun/install-readback.sh | tail -n 1)"
#
# The venv lives at ${SES_VENV:-/work/.venv-rerun}; about 800 MB from PyPI. Rerunning is cheap:
# an existing venv with the right version is kept.
set -euo pipefail

RERUN_VERSION="0.36.3"
VENV="${SES_VENV:-/work/.venv-rerun}"
PYTHON_BIN="${PYTHON:-python3}"

if [[ ! -x "$VENV/bin/python" ]]; then
    echo "creating venv at $VENV" >&2
    "$PYTHON_BIN" -m venv "$VENV"
fi

installed="$("$VENV/bin/python" -c 'import rerun; print(rerun.__version__)' 2>/dev/null || true)"
if [[ "$installed" != "$RERUN_VERSION" ]]; then
    echo "installing rerun-sdk==$RERUN_VERSION into $VENV (about 800 MB)" >&2
    "$VENV/bin/python" -m pip install --quiet --upgrade pip >&2
    "$VENV/bin/python" -m pip install --quiet "rerun-sdk==$RERUN_VERSION" >&2
fi

# The CLI would otherwise ask to send usage analytics on first run.
"$VENV/bin/rerun" analytics disable >&2

echo "rerun-sdk $("$VENV/bin/python" -c 'import rerun; print(rerun.__version__)') ready; run the tests with" >&2
echo "  SES_RERUN_PYTHON=$VENV/bin/python PATH=$VENV/bin:\$PATH cargo test -p ses_rerun --release" >&2
echo "$VENV/bin/python"
