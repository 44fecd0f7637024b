"""A small deterministic study for the runner's tests; also a script the tests start and kill:

    python tests/studies/toy_study.py OUT [--workers N]

runs :func:`chains` through ``studies.runner.run_study`` and writes ``OUT/toy.csv``.

Each row depends on the previous row of its chain (a stand-in for a warm-started solve), so a
resumed chain gives the same rows only if it is handed exactly the stored previous row.  Every
evaluation appends the point's name and the process id to the file named by ``$HYDE_TOY_COUNTER`` (if set), so tests
can count evaluations across worker processes.
"""
from __future__ import annotations

import argparse
import math
import os
import random
import sys
import time
from pathlib import Path

from studies.runner import Chain, Point, run_study, write_csv_atomic

COUNTER_ENV = "HYDE_TOY_COUNTER"


def chains(n_chains: int = 4, n_points: int = 6, sleep_s: tuple[float, float] = (0.1, 0.3), seed: int = 0,
           fail: tuple[str, ...] = (), interrupt: tuple[str, ...] = (), die: tuple[str, ...] = ()) -> list[Chain]:
    """``n_chains`` chains of ``n_points`` points named ``c<chain>.p<point>``; x and the sleep are seeded.

    Points named in ``fail`` raise ValueError, points named in ``interrupt`` raise KeyboardInterrupt,
    points named in ``die`` end the process evaluating them the first time the counter file (which
    ``die`` needs) shows them evaluated: a worker killed mid-point.
    """
    rng = random.Random(seed)
    out = []
    for c in range(n_chains):
        points = []
        for p in range(n_points):
            name = f"c{c}.p{p:02d}"
            spec = {"name": name, "chain": c, "x": round(rng.uniform(-2.0, 2.0), 6),
                    "sleep_s": round(rng.uniform(*sleep_s), 3)}
            if name in fail:
                spec["fail"] = True
            if name in interrupt:
                spec["interrupt"] = True
            if name in die:
                spec["die"] = True
            points.append(Point(key=name, spec=spec))
        out.append(Chain(tuple(points)))
    return out


def evaluate(spec: dict, previous: dict | None) -> dict:
    """A deterministic row from the spec and the previous row; sleeps ``spec['sleep_s']``."""
    started = time.perf_counter()
    counter = os.environ.get(COUNTER_ENV)
    if counter:
        with open(counter, "a") as fh:
            fh.write(f"{spec['name']} {os.getpid()}\n")
    if spec.get("fail"):
        raise ValueError(f"toy failure requested at {spec['name']}")
    if spec.get("interrupt"):
        raise KeyboardInterrupt
    if spec.get("die") and Path(counter).read_text().split().count(spec["name"]) == 1:
        os._exit(1)
    time.sleep(spec["sleep_s"])
    steps = previous["steps"] + 1 if previous else 1
    y = math.sin(3.0 * spec["x"]) / 3.0 + 0.5 * (previous["y"] if previous else 0.0) + steps / 7.0
    return {"name": spec["name"], "chain": spec["chain"], "steps": steps, "x": spec["x"], "y": y,
            "previous": previous["name"] if previous else None,
            "note": f"chain {spec['chain']}, step {steps}", "_seconds": time.perf_counter() - started}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    rows = run_study(args.out, chains(), evaluate, workers=args.workers, label="toy")
    write_csv_atomic(args.out / "toy.csv", rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
