#!/usr/bin/env python3
"""Compare one Lloyd iteration of scikit-learn's K-Means with ours (crate `infotheory`).

Both start from the same k-means++ centroids (scikit-learn's ``kmeans_plusplus``), run the same
number of iterations with tolerance 0, and are timed in the same run on the same data (the
fastest of ``--repeats`` runs each, since the machine may be shared). Each
inertia is then recomputed here in float64 from the returned centroids (every point to its
nearest centroid), so the two are compared on equal terms.

    python3 -m venv /tmp/venv-sk && /tmp/venv-sk/bin/pip install scikit-learn numpy
    /tmp/venv-sk/bin/python benches/compare_kmeans.py [--data X.npy] [--k 1000] [--iterations 30]

Without ``--data`` it generates 50 000 x 11 vectors shaped like the world2d distance sensor:
six distances in [0, 30] (three tool picking locations to the target and to the origin) and
a 5-dim one-hot of the selected location. The Rust side is the example binary
``crates/infotheory/examples/kmeans_timing.rs``, built here with ``cargo build --release``.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from sklearn.cluster import KMeans, kmeans_plusplus

ROOT = Path(__file__).resolve().parent.parent


def synthetic_sensor_data(n: int, seed: int) -> np.ndarray:
    """Distance-sensor-like vectors: |MiT|, |MiO| for an L-shaped tool, plus a one-hot."""
    rng = np.random.default_rng(seed)
    target = rng.uniform(-14.5, 14.5, size=(n, 2))
    tool = rng.uniform(-13.0, 13.0, size=(n, 2))
    phi = rng.uniform(-np.pi, np.pi, size=n)
    offsets = np.array([[-1.5, 0.0], [0.0, 0.0], [0.0, 3.0]])  # M1, M2 (middle), M3
    rot = np.stack([np.cos(phi), -np.sin(phi), np.sin(phi), np.cos(phi)], axis=1).reshape(n, 2, 2)
    picks = tool[:, None, :] + np.einsum("nij,mj->nmi", rot, offsets)
    to_target = np.linalg.norm(picks - target[:, None, :], axis=2)
    to_origin = np.linalg.norm(picks, axis=2)
    continuous = np.clip(np.concatenate([to_target, to_origin], axis=1), 0.0, 30.0)
    one_hot = np.eye(5)[rng.integers(0, 5, size=n)]
    return np.concatenate([continuous, one_hot], axis=1).astype(np.float32)


def inertia_f64(x: np.ndarray, centroids: np.ndarray, block: int = 2048) -> float:
    """Sum of squared distances to the nearest centroid, in float64."""
    x = x.astype(np.float64)
    c = centroids.astype(np.float64)
    c2 = (c * c).sum(axis=1)
    total = 0.0
    for i in range(0, len(x), block):
        xb = x[i : i + block]
        d2 = (xb * xb).sum(axis=1)[:, None] - 2.0 * xb @ c.T + c2[None, :]
        total += float(np.maximum(d2.min(axis=1), 0.0).sum())
    return total


def build_ours() -> Path:
    subprocess.run(
        ["cargo", "build", "--release", "-p", "infotheory", "--example", "kmeans_timing"],
        cwd=ROOT,
        check=True,
    )
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "examples" / "kmeans_timing"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, help="N x D float32 .npy (default: synthetic 50 000 x 11)")
    parser.add_argument("--k", type=int, default=1000, help="number of clusters")
    parser.add_argument("--iterations", type=int, default=30, help="Lloyd iterations for both")
    parser.add_argument("--seed", type=int, default=0, help="seed of the data and of k-means++")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of each; the fastest counts")
    parser.add_argument("--binary", type=Path, help="prebuilt kmeans_timing example (default: cargo build)")
    args = parser.parse_args()

    x = np.load(args.data) if args.data else synthetic_sensor_data(50_000, args.seed)
    x = np.ascontiguousarray(x, dtype=np.float32)
    init, _ = kmeans_plusplus(x, args.k, random_state=args.seed)
    init = np.ascontiguousarray(init, dtype=np.float32)
    binary = args.binary or build_ours()

    with tempfile.TemporaryDirectory() as tmp:
        points_path, init_path, out_path = (os.path.join(tmp, f) for f in ("x.npy", "init.npy", "c.npy"))
        np.save(points_path, x)
        np.save(init_path, init)

        # Ours first, after a pause: OpenMP/OpenBLAS workers of this process (k-means++ above)
        # keep spinning for a while and would steal the cores from the child process.
        time.sleep(2.0)
        ours = None
        for _ in range(args.repeats):
            run = subprocess.run(
                [str(binary), points_path, init_path, str(args.iterations), out_path],
                check=True,
                capture_output=True,
                text=True,
            )
            result = json.loads(run.stdout)
            if ours is None or result["seconds_per_iteration"] < ours["seconds_per_iteration"]:
                ours = result
        # scikit-learn: one short warm-up fit (thread pools, imports), then the timed fits.
        KMeans(args.k, init=init, n_init=1, max_iter=1, tol=0.0, algorithm="lloyd").fit(x)
        sk_per_iteration = float("inf")
        for _ in range(args.repeats):
            sk = KMeans(args.k, init=init, n_init=1, max_iter=args.iterations, tol=0.0, algorithm="lloyd")
            start = time.perf_counter()
            sk.fit(x)
            sk_per_iteration = min(sk_per_iteration, (time.perf_counter() - start) / sk.n_iter_)

        our_centroids = np.load(out_path).reshape(args.k, x.shape[1])

    try:
        from threadpoolctl import threadpool_info

        sk_threads = {p["internal_api"]: p["num_threads"] for p in threadpool_info()}
    except ImportError:
        sk_threads = "unknown"
    sk_inertia = inertia_f64(x, sk.cluster_centers_)
    our_inertia = inertia_f64(x, our_centroids)
    ratio = sk_per_iteration / ours["seconds_per_iteration"]
    print(f"data: {x.shape[0]} x {x.shape[1]}, k = {args.k}, cpus = {os.cpu_count()}")
    print(f"scikit-learn Lloyd: {sk.n_iter_} iterations, {1e3 * sk_per_iteration:.2f} ms/iteration, threads {sk_threads}")
    print(f"infotheory Lloyd:   {ours['iterations']} iterations, {1e3 * ours['seconds_per_iteration']:.2f} ms/iteration, rayon threads {ours['threads']}")
    print(f"speed-up per iteration: {ratio:.2f}x")
    print(f"inertia (float64, recomputed): scikit-learn {sk_inertia:.6e}, infotheory {our_inertia:.6e}, ratio {our_inertia / sk_inertia:.6f}")
    print(f"inertia (as reported): scikit-learn {sk.inertia_:.6e}, infotheory {ours['inertia']:.6e}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
