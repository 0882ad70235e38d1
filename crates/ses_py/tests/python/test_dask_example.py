"""examples/dask_sweep.py on a LocalCluster of 2 worker processes bound to 127.0.0.1: the
DataFrame it gathers equals the same trials run here, one by one, and the plot is written."""

import importlib.util
import subprocess
import sys

import pytest

pytest.importorskip("dask.distributed")
pd = pytest.importorskip("pandas")


def test_the_sweep_on_two_workers_matches_a_serial_run(repo, tmp_path):
    example = repo / "examples" / "dask_sweep.py"
    out = tmp_path / "sweep"
    done = subprocess.run(
        [sys.executable, str(example), "--workers", "2", "--seeds", "2", "--gate-sigmas", "0.5", "3.0",
         "--max-edges", "1", "2", "--out", str(out)],
        capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr
    frame = pd.read_csv(out / "outcomes.csv")
    assert len(frame) == 2 * 2 * 2
    assert (out / "bindings.png").stat().st_size > 1000

    spec = importlib.util.spec_from_file_location("dask_sweep", example)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    import egosphere as eg

    scenario = eg.Scenario.load(str(repo / "scenarios" / "demo.toml"))
    for row in frame.to_dict("records"):
        values = {"binding.gate_sigmas": row["binding.gate_sigmas"], "ses.max_edges": int(row["ses.max_edges"])}
        expected = module.trial(scenario, values, int(row["seed"]))
        for key in ("events", "foa_changes", "bindings", "rejected"):
            assert row[key] == expected[key], (values, row["seed"], key)
    # The grid matters: wider gates bind more.
    narrow = frame[frame["binding.gate_sigmas"] == 0.5]["bindings"].mean()
    wide = frame[frame["binding.gate_sigmas"] == 3.0]["bindings"].mean()
    assert wide > narrow
