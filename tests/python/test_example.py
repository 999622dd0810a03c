"""The example's model (examples/persistence_portfolio.py) against the dense reference."""
import importlib.util

import numpy as np

import apsolve
from conftest import SOURCE
from reference import persistent_optimum


def test_portfolio_example_model():
    spec = importlib.util.spec_from_file_location(
        "persistence_portfolio", SOURCE / "examples" / "persistence_portfolio.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    P, R, initial = example.arrays()
    m = apsolve.model(P, R, example.DISCOUNT, initial=initial,
                      factors=[("stock", 3, 1), ("property", 3, 3)])
    r = apsolve.solve(m)
    v_star = persistent_optimum(P, R, example.DISCOUNT, [3, 3], [1, 3], tol=1e-10)
    assert np.max(np.abs(r.values - v_star)) <= r.error_bound + 1e-9
    naive = apsolve.solve(m, method="naive")
    assert naive.objective < r.objective - 1e-3  # persistence costs the naive policy
