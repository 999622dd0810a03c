"""The module and the CLI give the same objective and policy on every shipped model, with
every solver."""
import numpy as np
import pytest

import apsolve
from conftest import SHIPPED_MODELS


@pytest.mark.parametrize("path", SHIPPED_MODELS, ids=lambda p: p.name)
@pytest.mark.parametrize("method", apsolve.METHODS)
def test_shipped_model_matches_cli(tmp_path, cli, path, method):
    sol = cli(path, tmp_path / "sol.json", "--method", method, "--threads", "1")
    m = apsolve.load(path)
    r = apsolve.solve(m, method=method, threads=1)
    assert r.converged == sol["converged"]
    assert abs(r.objective - sol["objective"]) <= 1e-12 * max(1.0, abs(sol["objective"]))
    values = np.array([sol["values"][s] for s in m.states])
    np.testing.assert_allclose(r.values, values, rtol=1e-12, atol=1e-12)
    assert len(sol["policy"]["phases"]) == len(r.policy) == m.period
    for t, phase in enumerate(sol["policy"]["phases"]):
        np.testing.assert_array_equal(np.array(phase["actions"]), r.policy[t])


def test_every_shipped_model_is_covered():
    assert {p.name for p in SHIPPED_MODELS} >= {"figure1.json", "figure1-slippery.json",
                                                "open-loop-trap.json"}
