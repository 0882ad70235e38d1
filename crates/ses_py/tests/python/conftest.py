"""Shared fixtures: the repository, the `ses` binary the Rust test driver points at, scenarios."""

import os
import pathlib
import shutil
import subprocess

import pytest

REPO = pathlib.Path(os.environ.get("SES_REPO", pathlib.Path(__file__).resolve().parents[4]))


@pytest.fixture
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture
def scenario_path():
    def path(name: str) -> str:
        return str(REPO / "scenarios" / name)

    return path


@pytest.fixture
def ses_bin() -> str:
    """The `ses` binary (SES_BIN from the Rust driver, else target/release/ses)."""
    candidate = os.environ.get("SES_BIN") or str(REPO / "target" / "release" / "ses")
    if not (os.path.exists(candidate) or shutil.which(candidate)):
        pytest.skip(f"no ses binary at {candidate}: build it (cargo build --release) or set SES_BIN")
    return candidate


@pytest.fixture
def ses_cli(ses_bin):
    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([ses_bin, *args], capture_output=True, text=True, timeout=600)

    return run
