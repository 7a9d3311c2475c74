"""Benchmark ``projective_camera.project`` (a script, not collected by pytest).

Run with ``python tests/bench/bench_project.py [--n 1000000] [--repeats 7]``. It projects N random
world points (Euclidean rows, shape (N, 3)) with

* ``projective_camera.project``,
* ``cv2.projectPoints`` (zero distortion, rvec from ``cv2.Rodrigues``, tvec = -R C),
* a per-point Python loop (``P @ [X, 1]`` then the divide, one point at a time), timed on
  10^4 points and extrapolated linearly to N,
* ``np.copy`` of the input array, the floor any function that reads and writes N points pays,

and prints the best time of several repeats and the ratios against the targets: at least 10x
faster than OpenCV, at least 80x faster than the loop, within 15x of the copy. The environment
(thread counts, ``OPENBLAS_CORETYPE``) is reported, never changed.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import cv2
import numpy as np
import projective_camera as pc

LOOP_POINTS = 10_000


def best_time(func, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


def project_loop(P, X):
    out = np.empty((len(X), 2))
    for i, point in enumerate(X):
        x = P @ np.append(point, 1.0)
        out[i] = x[:2] / x[2]
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10**6, help="number of points (10^6)")
    parser.add_argument("--repeats", type=int, default=7, help="repeats, best is kept (7)")
    args = parser.parse_args(argv)
    n, repeats = args.n, args.repeats

    rng = np.random.default_rng(20261213)
    K = pc.calibration_from_focal_pixels(800.0, 780.0, 320.0, 240.0)
    R = pc.rotation_z(0.3) @ pc.rotation_y(-0.2) @ pc.rotation_x(0.1)
    C = np.array([0.5, -1.0, -20.0])
    P = pc.projection_matrix(K, R, C)
    depth = rng.uniform(1.0, 50.0, n)
    camera_frame = np.column_stack([rng.uniform(-1.0, 1.0, (n, 2)) * depth[:, None], depth])
    X = np.ascontiguousarray(camera_frame @ R + C)  # world rows: R^T X_c + C
    rvec, _ = cv2.Rodrigues(R)
    tvec = -R @ C
    dist = np.zeros(5)

    # Same answers before timing anything.
    ours = pc.project(P, X)
    theirs = cv2.projectPoints(X, rvec, tvec, K, dist)[0].reshape(-1, 2)
    loop = project_loop(P, X[:LOOP_POINTS])
    np.testing.assert_allclose(ours, theirs, rtol=1e-9)
    np.testing.assert_allclose(ours[:LOOP_POINTS], loop, rtol=1e-12)

    # Round-robin: each round times every contender once, so a burst of load from other jobs
    # on a shared machine hits all of them rather than skewing one ratio.
    contenders = {
        "ours": lambda: pc.project(P, X),
        "copy": lambda: np.copy(X),
        "cv": lambda: cv2.projectPoints(X, rvec, tvec, K, dist),
        "loop": lambda: project_loop(P, X[:LOOP_POINTS]),
    }
    times = {name: [] for name in contenders}
    for _ in range(repeats):
        for name, func in contenders.items():
            times[name].append(best_time(func, 1))
    best = {name: min(t) for name, t in times.items()}
    median = {name: float(np.median(t)) for name, t in times.items()}
    scale = n / LOOP_POINTS
    t_ours, t_copy, t_cv = best["ours"], best["copy"], best["cv"]
    t_loop_small = best["loop"]
    t_loop = t_loop_small * scale

    print(f"projective_camera.project benchmark, N = {n:,} Euclidean points (ratios: best times)")
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, opencv {cv2.__version__} "
        f"(cv2 threads {cv2.getNumThreads()}), cpus {os.cpu_count()}, "
        f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}, "
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', '(unset)')}"
    )
    print(f"  {'':26s}   best of {repeats:<3d}     median")
    print(f"  projective_camera.project : {t_ours * 1e3:10.2f} ms {median['ours'] * 1e3:10.2f} ms")
    print(f"  cv2.projectPoints         : {t_cv * 1e3:10.2f} ms {median['cv'] * 1e3:10.2f} ms")
    print(
        f"  per-point Python loop     : {t_loop * 1e3:10.2f} ms "
        f"{median['loop'] * scale * 1e3:10.2f} ms  (timed on {LOOP_POINTS:,} points, "
        f"{t_loop_small * 1e3:.2f} ms, extrapolated x{scale:g})"
    )
    print(f"  np.copy of the input      : {t_copy * 1e3:10.2f} ms {median['copy'] * 1e3:10.2f} ms")
    checks = [
        ("faster than cv2.projectPoints", t_cv / t_ours, ">=", 10.0),
        ("faster than the Python loop", t_loop / t_ours, ">=", 80.0),
        ("slower than np.copy", t_ours / t_copy, "<=", 15.0),
    ]
    all_ok = True
    for label, ratio, op, target in checks:
        ok = ratio >= target if op == ">=" else ratio <= target
        all_ok &= ok
        verdict = "ok" if ok else "MISSED"
        print(f"  {label:30s}: {ratio:10.1f}x  (target {op} {target:g}x)  {verdict}")
    return 0 if all_ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
