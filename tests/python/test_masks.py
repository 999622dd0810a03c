"""State-dependent choices from arrays: the `available` mask of apsolve.model and
apsolve.from_csr, solved under the contract's persistence rule (a hold with no available
completion is released) against the independent numpy reference."""
import pickle

import numpy as np
import pytest

import apsolve
from reference import persistent_optimum, random_model


def masked(rng, S, A, fraction):
    mask = rng.random((S, A)) >= fraction
    mask[np.arange(S), rng.integers(0, A, size=S)] = True  # every state keeps one action
    return mask


@pytest.mark.parametrize("sizes,persistence", [([3], [3]), ([2, 2], [2, 3]), ([3, 2], [2, 4])])
def test_masked_model_matches_the_reference_optimum(sizes, persistence):
    rng = np.random.default_rng(7)
    S, A = 6, int(np.prod(sizes))
    P, R = random_model(rng, S=S, A=A)
    mask = masked(rng, S, A, 0.5)
    P[~mask.T] = 0.0  # pymdptoolbox style: no successors where the pair does not exist
    factors = [(f"f{k}", n, c) for k, (n, c) in enumerate(zip(sizes, persistence))]
    m = apsolve.model(P, R, 0.9, factors=factors, available=mask)
    expect = persistent_optimum(P, R, 0.9, sizes, persistence, available=mask)
    plain = persistent_optimum(P, R, 0.9, sizes, persistence)
    assert np.max(np.abs(expect - plain)) > 1e-3  # the mask matters for this model
    r = apsolve.solve(m, tolerance=1e-10)
    assert r.converged
    assert np.max(np.abs(np.asarray(r.values) - expect)) <= r.error_bound + 1e-9
    vi = apsolve.solve(m, method="ap-vi", tolerance=1e-10)
    assert np.max(np.abs(np.asarray(vi.values) - expect)) <= vi.error_bound + 1e-9
    # The unavailable rows are empty in the model's CSR, and pickling keeps the mask.
    lengths = np.diff(m.indptr).reshape(S, A)
    assert (lengths[~mask] == 0).all() and (lengths[mask] > 0).all()
    back = pickle.loads(pickle.dumps(m))
    assert apsolve.solve(back, tolerance=1e-10).objective == r.objective
    # The optimal policy, released holds included, is taken back by evaluate and simulate.
    ev = apsolve.evaluate(m, r.policy, tolerance=1e-11)
    assert np.max(np.abs(np.asarray(ev.values) - expect)) <= ev.error_bound + r.error_bound + 1e-9
    sim = apsolve.simulate(m, r.policy, episodes=200, horizon=50)
    assert sim.episodes == 200
    # A stationary proposal the state does not offer is executed by the rule: every entry of
    # stationary_policy is evaluable, and its value is at most the optimum.
    proposals = [int(np.flatnonzero(~mask[s])[0]) if (~mask[s]).any() else 0 for s in range(S)]
    st = apsolve.evaluate(m, m.stationary_policy(proposals), tolerance=1e-11)
    assert (np.asarray(st.values) <= expect + st.error_bound + r.error_bound + 1e-9).all()


def test_from_csr_takes_the_same_mask():
    rng = np.random.default_rng(3)
    S, A = 5, 2
    P, R = random_model(rng, S=S, A=A)
    mask = masked(rng, S, A, 0.4)
    dense = apsolve.model(P, R, 0.9, persistence=2, available=mask)
    full = apsolve.model(P, R, 0.9, persistence=2)  # the rows kept: from_csr drops them itself
    csr = apsolve.from_csr(full.indptr, full.indices, full.data, R.reshape(S * A), 0.9,
                           [("a", A, 2)], available=mask.reshape(S * A))
    assert apsolve.solve(csr, tolerance=1e-11).objective == pytest.approx(
        apsolve.solve(dense, tolerance=1e-11).objective, abs=1e-9)


def test_bad_masks_are_refused():
    rng = np.random.default_rng(5)
    P, R = random_model(rng, S=3, A=2)
    mask = np.ones((3, 2), dtype=bool)
    mask[1] = False
    with pytest.raises(ValueError, match="state 1 has no available joint action"):
        apsolve.model(P, R, 0.9, available=mask)
    with pytest.raises(ValueError, match=r"available must have shape \(3, 2\)"):
        apsolve.model(P, R, 0.9, available=np.ones(5, dtype=bool))
