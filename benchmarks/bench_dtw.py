"""DTW speed: cgda-gym's per-dimension discrepancy against tslearn and dtaidistance.

All in one run (this machine is shared and noisy, so only the ratios within a
run mean much). Each case times one call on random series of the given length:

* ``cgda``      cgda_gym.discrepancy(x, y): the paper's D (local cost |x - y|);
* ``tslearn``   tslearn.metrics.dtw_path_from_metric(x, y, metric="cityblock"),
                tslearn's DTW with the same local cost (its raw accumulated cost);
* ``tslearn-sq`` tslearn.metrics.dtw(x, y), tslearn's fastest DTW (squared
                Euclidean cost, a different score; for speed only);
* ``dtaidist``  dtaidistance.dtw.distance_fast(x, y, inner_dist="euclidean"),
                the C implementation with the same local cost (1-D only).

For n = 8 features every library is called once per dimension, except cgda,
which takes all dimensions in one call. Run: ``python benchmarks/bench_dtw.py``.
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np

import cgda_gym


def per_call_us(fn, min_time=0.2) -> float:
    """Median over 5 repeats of the mean time per call, in microseconds."""
    number = 1
    while timeit.timeit(fn, number=number) < min_time / 5:
        number *= 2
    return float(np.median(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6)


def cases(lengths, n_features_wide):
    for n in lengths:
        yield n, 1
    yield 100, n_features_wide


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lengths", type=int, nargs="+", default=[10, 50, 100, 500])
    parser.add_argument("--features", type=int, default=8, help="features of the wide case")
    parser.add_argument("--min-time", type=float, default=0.2, help="seconds per measurement")
    args = parser.parse_args(argv)

    from tslearn.metrics import dtw as ts_dtw, dtw_path_from_metric
    try:
        from dtaidistance import dtw as dtai
    except ImportError:
        dtai = None

    rng = np.random.default_rng(0)
    rows = []
    for n, dims in cases(args.lengths, args.features):
        x, y = rng.normal(size=(n, dims)), rng.normal(size=(n, dims))
        cols = [np.ascontiguousarray(x[:, d]) for d in range(dims)]
        rows_y = [np.ascontiguousarray(y[:, d]) for d in range(dims)]
        # same numbers first, then speed
        ours = cgda_gym.discrepancy(x, y)
        theirs = sum(dtw_path_from_metric(a[:, None], b[:, None], metric="cityblock")[1]
                     for a, b in zip(cols, rows_y)) / (2 * n)
        assert np.isclose(ours, theirs, rtol=1e-9), (n, dims, ours, theirs)
        t = {"cgda": per_call_us(lambda: cgda_gym.discrepancy(x, y), args.min_time),
             "tslearn": per_call_us(lambda: [dtw_path_from_metric(a[:, None], b[:, None],
                                                                  metric="cityblock")
                                             for a, b in zip(cols, rows_y)], args.min_time),
             "tslearn-sq": per_call_us(lambda: [ts_dtw(a, b) for a, b in zip(cols, rows_y)],
                                       args.min_time)}
        if dtai is not None:
            assert np.isclose(sum(dtai.distance_fast(a, b, inner_dist="euclidean")
                                  for a, b in zip(cols, rows_y)) / (2 * n), ours, rtol=1e-9)
            t["dtaidist"] = per_call_us(lambda: [dtai.distance_fast(a, b, inner_dist="euclidean")
                                                 for a, b in zip(cols, rows_y)], args.min_time)
        rows.append((n, dims, t))

    names = ["cgda", "tslearn", "tslearn-sq"] + (["dtaidist"] if dtai is not None else [])
    head = (f"| N = M | n | " + " | ".join(f"{k} µs" for k in names)
            + " | tslearn / cgda | tslearn-sq / cgda |"
            + (" cgda / dtaidist |" if dtai is not None else ""))
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for n, dims, t in rows:
        line = (f"| {n} | {dims} | " + " | ".join(f"{t[k]:.1f}" for k in names)
                + f" | {t['tslearn'] / t['cgda']:.0f}× | {t['tslearn-sq'] / t['cgda']:.1f}× |")
        if dtai is not None:
            line += f" {t['cgda'] / t['dtaidist']:.2f} |"
        print(line)
    if dtai is None:
        print("(dtaidistance is not installed: pip install dtaidistance for its column)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
