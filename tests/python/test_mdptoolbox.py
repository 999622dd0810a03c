"""apsolve.mdptoolbox against an independent dense solve and the CLI, on the textbook forest
problem and random dense and sparse models."""
import numpy as np
import pytest

import apsolve
from apsolve import mdptoolbox
from reference import expected_reward, persistent_optimum, stationary_value


def test_forest_is_the_textbook_problem():
    P, R = mdptoolbox.example.forest()
    assert P.shape == (2, 3, 3) and R.shape == (3, 2)
    np.testing.assert_array_equal(P[0], [[0.1, 0.9, 0], [0.1, 0, 0.9], [0.1, 0, 0.9]])
    np.testing.assert_array_equal(P[1], [[1, 0, 0], [1, 0, 0], [1, 0, 0]])
    np.testing.assert_array_equal(R, [[0, 0], [0, 1], [4, 2]])
    Ps, Rs = mdptoolbox.example.forest(S=5, r1=3, r2=1, p=0.2, is_sparse=True)
    Pd, Rd = mdptoolbox.example.forest(S=5, r1=3, r2=1, p=0.2)
    for a in range(2):
        np.testing.assert_array_equal(Ps[a].toarray(), Pd[a])
    np.testing.assert_array_equal(Rs, Rd)


@pytest.mark.parametrize("cls", [mdptoolbox.mdp.PolicyIteration, mdptoolbox.mdp.ValueIteration,
                                 mdptoolbox.mdp.PolicyIterationModified])
def test_forest_solvers(cls):
    P, R = mdptoolbox.example.forest()
    solver = cls(P, R, 0.9)
    solver.run()
    # Enumerate the 8 stationary policies by linear algebra: the optimum is the best of them.
    best = max((stationary_value(P, R, 0.9, np.array(pi)) for pi in np.ndindex(2, 2, 2)),
               key=lambda v: v.sum())
    eps = 1e-8 if cls is mdptoolbox.mdp.PolicyIteration else solver.epsilon
    assert np.max(np.abs(np.array(solver.V) - best)) <= eps
    assert isinstance(solver.V, tuple) and isinstance(solver.policy, tuple)
    assert solver.policy == (0, 0, 0)  # waiting is optimal at discount 0.9
    assert solver.iter >= 1 and solver.time >= 0 and solver.converged


def test_small_example():
    P, R = mdptoolbox.example.small()
    assert P.shape == (2, 2, 2) and R.shape == (2, 2)
    best = max((stationary_value(P, R.astype(float), 0.9, np.array(pi))
                for pi in np.ndindex(2, 2)), key=lambda v: v.sum())
    for solver in (mdptoolbox.mdp.ValueIteration(P, R, 0.9),
                   mdptoolbox.mdp.PolicyIteration(P, R, 0.9)):
        solver.run()
        assert np.max(np.abs(np.array(solver.V) - best)) <= (solver.epsilon or 1e-8)
        v_pi = stationary_value(P, R.astype(float), 0.9, np.array(solver.policy))
        assert np.max(np.abs(v_pi - best)) <= 1e-6


@pytest.mark.parametrize("is_sparse", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_models_within_epsilon(is_sparse, seed):
    np.random.seed(seed)
    S, A = 12, 3
    P, R = mdptoolbox.example.rand(S, A, is_sparse=is_sparse)
    Pd = np.stack([p.toarray() for p in P]) if is_sparse else P
    Rd = np.stack([r.toarray() for r in R]) if is_sparse else R
    np.testing.assert_allclose(Pd.sum(axis=2), 1.0, rtol=0, atol=1e-12)
    v_star = persistent_optimum(Pd, expected_reward(Pd, Rd), 0.9, [A], [1])
    for solver in (mdptoolbox.mdp.ValueIteration(P, R, 0.9, epsilon=1e-4),
                   mdptoolbox.mdp.PolicyIterationModified(P, R, 0.9, epsilon=1e-4, max_iter=100),
                   mdptoolbox.mdp.PolicyIteration(P, R, 0.9)):
        solver.run()
        assert solver.converged
        assert np.max(np.abs(np.array(solver.V) - v_star)) <= (solver.epsilon or 1e-8)
        # The policy's own value, by a dense linear solve, is (near-)optimal.
        v_pi = stationary_value(Pd, expected_reward(Pd, Rd), 0.9, np.array(solver.policy))
        assert np.max(v_star - v_pi) <= 2 * (solver.epsilon or 1e-8) * 0.9 / 0.1 + 1e-9


def test_persistence_argument():
    P, R = mdptoolbox.example.forest(S=4)
    vi = mdptoolbox.mdp.ValueIteration(P, R, 0.9, epsilon=1e-6, persistence=3)
    vi.run()
    v_star = persistent_optimum(P, R, 0.9, [2], [3])
    assert np.max(np.abs(np.array(vi.V) - v_star)) <= 1e-6
    assert len(vi.result.policy) == 3 and vi.model.period == 3
    np.random.seed(3)
    P, R = mdptoolbox.example.rand(6, 4)
    pi = mdptoolbox.mdp.PolicyIteration(P, R, 0.95, persistence=[("x", 2, 2), ("y", 2, 3)])
    pi.run()
    v_star = persistent_optimum(P, expected_reward(P, R), 0.95, [2, 2], [2, 3])
    assert np.max(np.abs(np.array(pi.V) - v_star)) <= 1e-8


def test_max_iter_is_honoured():
    np.random.seed(4)
    P, R = mdptoolbox.example.rand(10, 3)
    vi = mdptoolbox.mdp.ValueIteration(P, R, 0.99, epsilon=1e-10, max_iter=5)
    vi.run()
    assert vi.iter == 5 and not vi.converged and vi.result.status == "iteration limit reached"


def test_agrees_with_cli(tmp_path, cli):
    np.random.seed(5)
    P, R = mdptoolbox.example.rand(15, 4, is_sparse=True)
    pi = mdptoolbox.mdp.PolicyIteration(P, R, 0.9, persistence=[("x", 2, 2), ("y", 2, 1)])
    pi.run()
    path = tmp_path / "rand.json"
    pi.model.save(str(path))
    sol = cli(path, tmp_path / "sol.json", "--evaluation", "direct")  # PolicyIteration's
    assert abs(sol["objective"] - pi.result.objective) <= 1e-12 * max(1, abs(sol["objective"]))
    for t, phase in enumerate(sol["policy"]["phases"]):
        np.testing.assert_array_equal(np.array(phase["actions"]), pi.result.policy[t])


def test_bad_persistence_raises_value_error():
    P, R = mdptoolbox.example.forest()
    with pytest.raises(ValueError, match=r"persistence must be an integer from 1"):
        mdptoolbox.mdp.PolicyIteration(P, R, 0.9, persistence=0)
