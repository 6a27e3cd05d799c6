"""Bench P4: the vectorised model against a plain Python loop of scalar calls over (slip, station) points.

Both paths call the same :func:`model.predict.predict` (no second implementation); the loop calls it
once per point with Python floats, the vectorised run once for all points. Prints the timings and
the speed-up (median of several runs). Run: ``.venv/bin/python bench/bench_model.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import fields

import numpy as np

from model.parameters import TerrainProperties
from model.predict import contact_geometry, predict
from model.terrain import TerrainProfile

N_POINTS = 100_000


def _points(n: int, seed: int = 2009) -> tuple[np.ndarray, TerrainProperties]:
    rng = np.random.default_rng([seed, 4])
    profile = TerrainProfile.draw("undrained", seed, n_stations=1000)
    x = rng.uniform(0.0, 200.0, n)
    return rng.uniform(0.05, 0.6, n), profile.at(x)


def run(quick: bool = False) -> dict:
    """Time both paths; ``quick`` loops over 2 000 points (timed per point) instead of 100 000."""
    repeats = 3 if quick else 5
    n_loop = 2_000 if quick else N_POINTS
    slips, terrain = _points(N_POINTS)
    contact = contact_geometry(34.5e3, 0.03)

    vector_s = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        vec = predict(slips, terrain, contact).tractive_force_n
        vector_s.append(time.perf_counter() - t0)

    names = [f.name for f in fields(TerrainProperties)]
    columns = [np.asarray(getattr(terrain, n))[:n_loop].tolist() for n in names]
    loop_s, loop_force = [], []
    for _ in range(1 if not quick else repeats):
        t0 = time.perf_counter()
        loop_force = [
            float(predict(s, TerrainProperties(*props), contact).tractive_force_n)
            for s, *props in zip(slips[:n_loop].tolist(), *columns, strict=True)
        ]
        loop_s.append(time.perf_counter() - t0)

    vector_per_point = float(np.median(vector_s)) / N_POINTS
    loop_per_point = float(np.median(loop_s)) / n_loop
    return {
        "points": N_POINTS,
        "loop_points": n_loop,
        "vectorised_s": float(np.median(vector_s)),
        "loop_s_per_100k": loop_per_point * N_POINTS,
        "speedup": loop_per_point / vector_per_point,
        "max_rel_diff": float(np.max(np.abs(np.array(loop_force) - vec[:n_loop]) / np.abs(vec[:n_loop]))),
        "repeats": {"vectorised": len(vector_s), "loop": len(loop_s)},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="loop over 2 000 points only")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args()
    result = run(args.quick)
    if args.json:
        print(json.dumps(result, indent=1))
        return
    print(f"vectorised: {result['vectorised_s'] * 1e3:.1f} ms for {result['points']} points (median)")
    print(
        f"scalar loop: {result['loop_s_per_100k']:.2f} s per {result['points']} points "
        f"(timed over {result['loop_points']})"
    )
    print(
        f"speed-up: {result['speedup']:.0f}x (target >= 50x); max relative difference "
        f"{result['max_rel_diff']:.1e}"
    )


if __name__ == "__main__":
    main()
