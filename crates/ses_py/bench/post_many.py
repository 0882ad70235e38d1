"""post_many of 100,000 events from NumPy arrays beside the plain Rust loop of Ses::post on the
same events, alternated in one process (a fair A/B on a noisy machine); prints the medians and
the ratio of each pair. The issue's target: post_many within 2x the Rust loop.

    python crates/ses_py/bench/post_many.py [--events 100000] [--reps 7]
"""

import argparse
import statistics
import time

import numpy as np

import egosphere as eg


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--events", type=int, default=100_000)
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--frequency", type=int, default=14)
    args = parser.parse_args()
    rng = np.random.default_rng(1)
    n = args.events
    t = np.sort(rng.uniform(0.0, 100.0, n))
    az = rng.uniform(-180.0, 180.0, n)
    el = np.degrees(np.arcsin(rng.uniform(-1.0, 1.0, n)))
    options = {"frequency": args.frequency}
    rust, python, ratios = [], [], []
    for _ in range(args.reps):
        base = eg._native.reference_post_loop(t, az, el, "ir_motion", "ir", options)
        ses = eg.Ses(options)
        start = time.perf_counter()
        ids = ses.post_many(t=t, az=az, el=el, spm="ir_motion", sensor="ir")
        ours = time.perf_counter() - start
        assert ids[-1] == n - 1
        rust.append(base)
        python.append(ours)
        ratios.append(ours / base)
    print(f"{n} events, N = {args.frequency}, {args.reps} alternated pairs")
    print(f"  Rust Ses::post loop   median {statistics.median(rust) * 1e3:8.1f} ms  ({statistics.median(rust) / n * 1e9:.0f} ns/event)")
    print(f"  Ses.post_many (NumPy) median {statistics.median(python) * 1e3:8.1f} ms  ({statistics.median(python) / n * 1e9:.0f} ns/event)")
    print(f"  ratio per pair: median {statistics.median(ratios):.3f}, min {min(ratios):.3f}, max {max(ratios):.3f} (target <= 2)")


if __name__ == "__main__":
    main()
