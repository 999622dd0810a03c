"""Per-call overhead of apsolve.solve over the C++ API (docs/python.md, "Overhead").

Solves N small random models (S = 20 states, A = 4 joint actions as two binary factors with
persistences (1, 2)) in a Python loop, and the same models in a C++ loop inside the extension
(apsolve._apsolve.cpp_solve_loop, straight calls of solve_ap_pi); the difference per call is
what Python adds. Run: PYTHONPATH=build/python /usr/bin/python3 python/benchmarks/overhead.py
"""
import argparse
import time

import numpy as np

import apsolve
from apsolve import _apsolve


def random_models(n, S=20, A=4, successors=4, seed=1):
    """n models from (P, R) arrays; returns them and the seconds the n builds took."""
    rng = np.random.default_rng(seed)
    arrays = []
    for _ in range(n):
        keys = rng.random((A, S, S))
        keep = keys <= np.partition(keys, successors - 1, axis=2)[:, :, successors - 1:successors]
        P = np.where(keep, rng.random((A, S, S)) + 0.1, 0.0)
        arrays.append((P / P.sum(axis=2, keepdims=True), rng.random((S, A))))
    t0 = time.perf_counter()
    built = [apsolve.model(P, R, 0.95, factors=[("x", 2, 1), ("y", 2, 2)]) for P, R in arrays]
    return built, time.perf_counter() - t0


def measure(models, tolerance, threads, repeats, chunk=100):
    """us per solve of each path. The three paths run interleaved on chunks of `chunk` models,
    and each chunk counts with its fastest of `repeats` runs, so that load from elsewhere on
    the machine falls on all three alike and mostly drops out."""
    def cpp(ms):
        return _apsolve.cpp_solve_loop(ms, "ap-pi", tolerance, threads)

    def raw(ms):
        t0 = time.perf_counter()
        for m in ms:
            _apsolve.solve(m, "ap-pi", "sweeps", tolerance, 1000, 10_000_000, threads, None, 0, 0)
        return time.perf_counter() - t0

    def py(ms):
        t0 = time.perf_counter()
        for m in ms:
            apsolve.solve(m, tolerance=tolerance, threads=threads)
        return time.perf_counter() - t0

    paths = {"cpp": cpp, "raw": raw, "py": py}
    total = dict.fromkeys(paths, 0.0)
    for i in range(0, len(models), chunk):
        part = models[i:i + chunk]
        best = dict.fromkeys(paths, float("inf"))
        for _ in range(repeats):
            for name, run in paths.items():
                best[name] = min(best[name], run(part))
        for name in paths:
            total[name] += best[name]
    return {k: 1e6 * v / len(models) for k, v in total.items()}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    models, build = random_models(args.models)
    n = len(models)
    print(f"{n} models, S = 20, A = 4 (factors 2 x 2, persistence 1, 2), AP-PI, "
          f"{args.threads} thread(s), best of {args.repeats}")
    print(f"building from (P, R) arrays: {1e6 * build / n:.1f} us per model")
    # tolerance 1e-8: the real solve; 1e3: a solve that stops after its first evaluation, so
    # that the overhead is not lost in the noise of a loaded machine.
    for tolerance in (1e-8, 1e3):
        t = measure(models, tolerance, args.threads, args.repeats)
        print(f"tolerance {tolerance:g}:")
        print(f"  C++ API loop (solve_ap_pi)      {t['cpp']:8.1f} us per solve")
        print(f"  apsolve._apsolve.solve (dict)   {t['raw']:8.1f} us per solve, "
              f"overhead {t['raw'] - t['cpp']:6.1f} us")
        print(f"  apsolve.solve (Result)          {t['py']:8.1f} us per solve, "
              f"overhead {t['py'] - t['cpp']:6.1f} us")


if __name__ == "__main__":
    main()
