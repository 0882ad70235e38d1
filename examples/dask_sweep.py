"""A parameter sweep of an SES scenario on a Dask cluster: every (grid point, seed) trial runs as
one task (egosphere.run, with the GIL released), the outcomes come back as a pandas DataFrame,
and one plot is drawn from it.

    python examples/dask_sweep.py --out sweep                      # a LocalCluster on 127.0.0.1
    python examples/dask_sweep.py --scheduler tcp://head:8786      # a real cluster's scheduler

On a real cluster (dask-jobqueue on Slurm, dask-kubernetes, `dask scheduler` + `dask worker` by
hand) only the scheduler address changes; every worker needs `egosphere` installed and the
scenario file at the same path (or pass the Scenario object, which pickles as its TOML).
"""

from __future__ import annotations

import argparse
import itertools
import pathlib
import sys
from typing import Any

import egosphere as eg

REPO = pathlib.Path(__file__).resolve().parents[1]


def trial(scenario: eg.Scenario, values: dict[str, Any], seed: int) -> dict[str, Any]:
    """One trial: the scenario with `values`, run with `seed`; its outcome as one row."""
    results = eg.run(scenario, seed=seed, values=values)
    summary = results.summary
    foa = results.of_kind("foa")
    # How long the focus stays put: the mean time between focus changes.
    dwell = summary["t"] / max(1, summary["foa_changes"])
    row: dict[str, Any] = dict(values)
    row.update(
        seed=seed,
        events=summary["events"],
        rejected=summary["rejected"],
        foa_changes=summary["foa_changes"],
        bindings=summary["bindings"],
        mean_dwell_s=dwell,
        max_salience=max((line["salience"] for line in foa), default=0.0),
    )
    return row


def sweep(client, scenario: eg.Scenario, grid: dict[str, list[Any]], seeds: list[int]):
    """Maps `trial` over every grid point and seed on the cluster; returns a DataFrame."""
    import pandas as pd

    keys = list(grid)
    points = [dict(zip(keys, combination)) for combination in itertools.product(*grid.values())]
    # Check every point before sending anything: a typo fails here, not on a worker.
    for point in points:
        scenario.with_values(point)
    [remote] = client.scatter([scenario], broadcast=True)
    futures = [client.submit(trial, remote, point, seed, pure=False) for point in points for seed in seeds]
    return pd.DataFrame(client.gather(futures))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default=str(REPO / "scenarios" / "demo.toml"))
    parser.add_argument("--scheduler", help="a running scheduler's address; default: a LocalCluster on 127.0.0.1")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    parser.add_argument("--seeds", type=int, default=4, help="seeds 0..N per grid point (default 4)")
    parser.add_argument(
        "--gate-sigmas", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0], help="binding.gate_sigmas values"
    )
    parser.add_argument("--max-edges", type=int, nargs="+", default=[1, 2], help="ses.max_edges values")
    parser.add_argument("--out", default="sweep", help="folder for outcomes.csv and bindings.png")
    args = parser.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    scenario = eg.Scenario.load(args.scenario)
    grid = {"binding.gate_sigmas": args.gate_sigmas, "ses.max_edges": args.max_edges}
    if args.scheduler:
        cluster, client = None, Client(args.scheduler)
    else:
        # Loopback only, a free port, no dashboard: nothing listens beyond this machine.
        cluster = LocalCluster(
            n_workers=args.workers,
            threads_per_worker=1,
            host="127.0.0.1",
            scheduler_port=0,
            dashboard_address=None,
            processes=True,
        )
        client = Client(cluster)
    try:
        frame = sweep(client, scenario, grid, list(range(args.seeds)))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    frame.to_csv(out / "outcomes.csv", index=False)
    table = frame.groupby(["binding.gate_sigmas", "ses.max_edges"])[["foa_changes", "bindings", "mean_dwell_s"]].mean()
    print(table.to_string())

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for max_edges, group in frame.groupby("ses.max_edges"):
        means = group.groupby("binding.gate_sigmas")["bindings"].mean()
        ax.plot(means.index, means.values, marker="o", label=f"max_edges = {max_edges}")
    ax.set_xlabel("temporal binding gate width (standard deviations of latency jitter)")
    ax.set_ylabel(f"bindings per run (mean of {args.seeds} seeds)")
    ax.set_title(f"{scenario.name}: bindings against the gate's width")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "bindings.png", dpi=100)
    print(f"wrote {out / 'outcomes.csv'} ({len(frame)} trials) and {out / 'bindings.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
