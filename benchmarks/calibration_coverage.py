"""Coverage of hyde calibrate's 95 % intervals on synthetic cabin data (issue 25, item 1).

The cabin calibration's own model (optimize/cabin_calibration.py, its priors) at 12 frequencies,
0.25-3 Hz, Gaussian noise of 0.2 %, 1 % and 5 % (standard deviations of the damping), one fit
start (the priors') per draw; three truths: drawn from the priors each draw, the issue's 70 ms and
valve gains 1.0 / 0.8, and 50 ms and 1.5 / 0.6 (2-3 prior sd away).  For each, per parameter: the
draws whose interval covers the truth, the draws that flag the prior as dominating, the mean error.
tests/optimize/test_calibrate_coverage.py asserts the cases that meet the issue's 17 of 20 with
20 draws; this runs 40 (about 10 minutes on a loaded 2-core machine).

    .venv/bin/python benchmarks/calibration_coverage.py [--draws 40] [--seed 1]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from _common import DEFAULT_OUT, machine  # noqa: E402
from optimize import cabin_calibration as cabin  # noqa: E402
from optimize.calibrate import synthetic_coverage  # noqa: E402
from optimize.result_file import write_json_atomic  # noqa: E402

FREQUENCIES = np.linspace(0.25, 3.0, 12)
NAMES = [p.name for p in cabin.PARAMETERS]
TRUTHS = {
    "drawn from the priors": lambda rng: {p.name: rng.normal(p.prior_mean, p.prior_sd) for p in cabin.PARAMETERS},
    "70 ms, 1.0 / 0.8": dict(zip(NAMES, (0.070, 1.0, 0.8))),
    "50 ms, 1.5 / 0.6": dict(zip(NAMES, (0.050, 1.5, 0.6))),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=40)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default=str(DEFAULT_OUT / "calibration_coverage.json"))
    args = parser.parse_args(argv)
    predict = cabin.predictor({"frequency": FREQUENCIES, "amplitude": np.radians(np.full(FREQUENCIES.size, 4.0))})
    rows = []
    for label, truth in TRUTHS.items():
        for sigma in (0.002, 0.01, 0.05):
            start = time.perf_counter()
            result = synthetic_coverage(list(cabin.PARAMETERS), predict, truth, sigma, args.draws, seed=args.seed,
                                        valleys=True)
            rows.append({"truth": label, "sigma": sigma, **result, "wall_s": time.perf_counter() - start})
            print(f"{label:22s} sigma {sigma:5.3f}: covered " + ", ".join(
                f"{n} {result['covered'][n]}/{args.draws} (Gauss-Newton {result['covered_gauss_newton'][n]})"
                for n in NAMES) + "; prior dominates " + ", ".join(
                f"{result['prior_dominated'][n]}" for n in NAMES) + f"; failed fits {result['failed']}", flush=True)
    write_json_atomic(Path(args.out), {"machine": machine(), "draws": args.draws, "seed": args.seed, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
