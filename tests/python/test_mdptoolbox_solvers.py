"""The mdptoolbox classes beyond value and policy iteration (ValueIterationGS, LP, QLearning,
FiniteHorizon, RelativeValueIteration), PolicyIteration's exact V, undiscounted inputs and
persistence= on every class, against independent numpy computations (reference.py)."""
import itertools

import numpy as np
import pytest

import apsolve
from apsolve import mdptoolbox
from reference import (expected_reward, finite_horizon, persistent_gain, persistent_optimum,
                       persistent_relative_values, stationary_gain, stationary_relative_values,
                       stationary_value)

mdp = mdptoolbox.mdp
pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")  # np.matrix


def problems():
    P, R = mdptoolbox.example.forest(S=4, p=0.2)
    yield "forest", P, R.astype(float)
    P, R = mdptoolbox.example.small()
    yield "small", P, R.astype(float)
    np.random.seed(7)
    P, R3 = mdptoolbox.example.rand(6, 3)
    yield "rand", P, expected_reward(P, R3)


def best_stationary(P, R, discount):
    S, A = R.shape
    values = [stationary_value(P, R, discount, np.array(pi))
              for pi in itertools.product(range(A), repeat=S)]
    return max(values, key=lambda v: v.sum())


@pytest.mark.parametrize("name,P,R", list(problems()))
def test_policy_iteration_and_lp_values_are_exact(name, P, R):
    v_star = best_stationary(P, R, 0.95)
    for solver in (mdp.PolicyIteration(P, R, 0.95), mdp.LP(P, R, 0.95)):
        solver.run()
        # V is the value of the returned policy by a dense linear solve, to rounding.
        v_pi = stationary_value(P, R, 0.95, np.array(solver.policy))
        scale = np.max(np.abs(v_pi))
        assert np.max(np.abs(np.array(solver.V) - v_pi)) <= 1e-13 * scale, name
        assert np.max(np.abs(np.array(solver.V) - v_star)) <= 1e-12 * scale, name
    iterative = mdp.PolicyIteration(P, R, 0.95, eval_type="iterative")
    iterative.run()
    assert np.max(np.abs(np.array(iterative.V) - v_star)) <= 1e-8


def test_policy_iteration_arguments_are_checked():
    P, R = mdptoolbox.example.forest()
    with pytest.raises(ValueError, match="eval_type"):
        mdp.PolicyIteration(P, R, 0.9, eval_type=2)
    with pytest.raises(ValueError, match="policy0"):
        mdp.PolicyIteration(P, R, 0.9, policy0=[0, 2, 0])
    pi = mdp.PolicyIteration(P, R, 0.9, policy0=[1, 1, 1])
    assert list(pi.policy) == [1, 1, 1]  # before run(), the starting policy
    greedy = mdp.PolicyIteration(P, R, 0.9)
    assert list(greedy.policy) == list(np.argmax(R, axis=1)) and not np.any(greedy.V)
    pi.run()
    assert pi.policy == (0, 0, 0)


@pytest.mark.parametrize("name,P,R", list(problems()))
def test_value_iteration_gs_is_within_epsilon(name, P, R):
    v_star = best_stationary(P, R, 0.9)
    for eps in (0.01, 1e-6):
        vi = mdp.ValueIterationGS(P, R, 0.9, epsilon=eps)
        vi.run()
        assert vi.converged and np.max(np.abs(np.array(vi.V) - v_star)) <= eps, name
    capped = mdp.ValueIterationGS(P, R, 0.9, epsilon=1e-12, max_iter=3)
    capped.run()
    assert capped.iter == 3 and not capped.converged


@pytest.mark.parametrize("N", [1, 3, 10])
@pytest.mark.parametrize("name,P,R", list(problems()))
def test_finite_horizon_is_backward_induction(name, P, R, N):
    h = np.linspace(-1, 1, P.shape[1])
    for discount in (0.9, None, 1):
        fh = mdp.FiniteHorizon(P, R, discount, N, h=h)
        fh.run()
        ref = finite_horizon(P, R, 1.0 if discount is None else discount, N, [P.shape[0]], [1], h)
        assert fh.V.shape == (P.shape[1], N + 1) and fh.policy.shape == (P.shape[1], N)
        for n in range(N + 1):
            np.testing.assert_allclose(fh.V[:, n], ref[n][:, 0], rtol=1e-13, atol=1e-13)
        # The policy attains the values: one backup with it gives V[:, n].
        for n in range(N):
            a = fh.policy[:, n]
            q = R[np.arange(len(a)), a] + (fh.discount * P[a, np.arange(len(a))] @ fh.V[:, n + 1])
            np.testing.assert_allclose(q, fh.V[:, n], rtol=1e-13, atol=1e-13)


def test_finite_horizon_with_persistence():
    np.random.seed(11)
    P, R3 = mdptoolbox.example.rand(5, 4)
    R = expected_reward(P, R3)
    N = 7
    fh = mdp.FiniteHorizon(P, R3, 0.95, N, persistence=[("x", 2, 2), ("y", 2, 3)])
    fh.run()
    ref = finite_horizon(P, R, 0.95, N, [2, 2], [2, 3])
    for n in range(N + 1):
        fixed = fh.model.fixed_parts(n)
        for prev in range(4):
            np.testing.assert_allclose(fh.V_tables[n][:, fixed[prev]], ref[n][:, prev],
                                       rtol=1e-13, atol=1e-13)
        if fh.V_tables[n].shape[1] > 1 and n < N:
            assert np.all(np.isnan(fh.V[:, n])) and np.all(fh.policy[:, n] == -1)
        else:
            np.testing.assert_allclose(fh.V[:, n], ref[n][:, 0], rtol=1e-13, atol=1e-13)
    # The long horizon approaches the discounted optimum under the same persistence.
    long = mdp.FiniteHorizon(P, R3, 0.5, 60, persistence=[("x", 2, 2), ("y", 2, 3)])
    long.run()
    v_star = persistent_optimum(P, R, 0.5, [2, 2], [2, 3])
    assert np.max(np.abs(long.V[:, 0] - v_star)) <= (0.5 ** 60 * np.abs(R).max() / 0.5
                                                     + 4e-16 * np.abs(v_star).max())  # rounding


@pytest.mark.parametrize("name,P,R", list(problems()))
def test_relative_value_iteration_average_reward(name, P, R):
    S, A = R.shape
    gains = {pi: stationary_gain(P, R, np.array(pi))
             for pi in itertools.product(range(A), repeat=S)}
    g_star = max(gains.values())
    for eps in (0.01, 1e-8):
        rvi = mdp.RelativeValueIteration(P, R, epsilon=eps)
        rvi.run()
        assert rvi.converged and rvi.error_bound <= eps
        assert abs(rvi.average_reward - g_star) <= rvi.error_bound + 1e-12, name
        assert g_star - gains[rvi.policy] <= eps + 1e-12
        # Unichain: every state's optimal average is g*, each within its own half-width.
        assert len(rvi.gains) == S and np.max(np.abs(np.array(rvi.gains) - g_star)) <= eps / 2 + 1e-12
        # V: the returned policy's relative values, pymdptoolbox's normalisation V[S-1] = gain.
        g_pi, h = stationary_relative_values(P, R, np.array(rvi.policy))
        assert rvi.unichain and abs(rvi.gain - g_pi) <= 1e-12 * max(1.0, abs(g_pi)), name
        assert len(rvi.V) == S and rvi.V[S - 1] == rvi.gain
        np.testing.assert_allclose(rvi.V, h, rtol=0, atol=1e-11 * max(1.0, np.abs(h).max()))
        # The policy's exact gain is in the enclosure: it is the reported average (optimal
        # policies on these models: exact).
        assert rvi.average_reward == rvi.gain
        assert abs(rvi.gain - g_star) <= 1e-12 * max(1.0, abs(g_star)), name


def test_relative_value_iteration_documented_examples():
    # pymdptoolbox's docstrings: forest, average 3.24, policy (0, 0, 0), and the relative
    # values its test comments out (-4.36, -0.76, 3.24): here exact.
    P, R = mdptoolbox.example.forest()
    rvi = mdp.RelativeValueIteration(P, R)
    assert rvi.gain == 0.0 and not np.any(rvi.V)  # before run(), as there
    rvi.run()
    assert rvi.policy == (0, 0, 0)
    assert abs(rvi.average_reward - 3.24) <= 1e-14 and rvi.error_bound <= 0.01
    np.testing.assert_allclose(rvi.V, [-4.36, -0.76, 3.24], rtol=0, atol=1e-13)
    assert abs(rvi.gain - 3.24) <= 1e-14
    # The two-state example: policy (1, 0), 0 -> 1 paying 10, 1 -> 0 w.p. 0.8 paying -1:
    # stationary (4/9, 5/9), gain 35/9 and V = (10, 35/9). pymdptoolbox's last iterate stops
    # 0.0037 short of 35/9 (it documents 3.88523...).
    P = np.array([[[0.5, 0.5], [0.8, 0.2]], [[0, 1], [0.1, 0.9]]])
    R = np.array([[5, 10], [-1, 2]])
    rvi = mdp.RelativeValueIteration(P, R)
    rvi.run()
    assert rvi.policy == (1, 0)
    np.testing.assert_allclose(rvi.V, [10.0, 35 / 9], rtol=0, atol=1e-13)
    assert abs(rvi.average_reward - 35 / 9) <= 1e-14


def test_relative_value_iteration_with_persistence():
    np.random.seed(5)
    P, R3 = mdptoolbox.example.rand(5, 2, mask=np.ones((5, 5)))
    R = expected_reward(P, R3)
    for c in (2, 3):
        rvi = mdp.RelativeValueIteration(P, R3, epsilon=1e-9, persistence=c)
        rvi.run()
        g = persistent_gain(P, R, [2], [c])
        assert rvi.converged and abs(rvi.average_reward - g) <= rvi.error_bound + 1e-10
        assert len(rvi.policy_tables) == c
        # V: relative values of the chain over (phase, state, held action), at phase 0.
        g_pi, h = persistent_relative_values(P, R, c, np.array(rvi.policy))
        assert rvi.unichain and abs(rvi.gain - g_pi) <= 1e-12 and abs(g_pi - g) <= 1e-8
        np.testing.assert_allclose(rvi.V, h, rtol=0, atol=1e-11)
    free = mdp.RelativeValueIteration(P, R3, epsilon=1e-9)
    free.run()
    assert free.average_reward >= rvi.average_reward - 2e-9  # persistence cannot help


def test_relative_value_iteration_periodic_and_multichain():
    # A periodic chain, where plain relative value iteration oscillates: average 1/2.
    P = np.array([[[0.0, 1.0], [1.0, 0.0]]])
    R = np.array([[1.0], [0.0]])
    rvi = mdp.RelativeValueIteration(P, R, epsilon=1e-9)
    rvi.run()
    assert rvi.converged and abs(rvi.average_reward - 0.5) <= rvi.error_bound + 1e-15
    assert np.allclose(rvi.gains, 0.5, atol=1e-9)
    # h(0) + g = 1 + h(1), V[1] = g: V = (1, 1/2), exact although the chain is periodic.
    np.testing.assert_allclose(rvi.V, [1.0, 0.5], rtol=0, atol=1e-15)
    # Multichain: from state 0 action 1 enters absorbing state 1 (reward 3 per step), action 0
    # absorbing state 2 (reward 2); state 0 itself pays 10 once. Gains (3, 3, 2), by hand.
    P = np.zeros((2, 3, 3))
    P[0, 0, 2] = P[1, 0, 1] = 1.0
    P[:, 1, 1] = P[:, 2, 2] = 1.0
    R = np.array([[10.0, 10.0], [3.0, 3.0], [2.0, 2.0]])
    rvi = mdp.RelativeValueIteration(P, R, epsilon=1e-10)
    with pytest.warns(RuntimeWarning, match="2 recurrent classes"):
        rvi.run()
    assert rvi.converged and rvi.policy[0] == 1
    np.testing.assert_allclose(rvi.gains, [3.0, 3.0, 2.0], atol=1e-10)
    assert abs(rvi.average_reward - 3.0) <= rvi.error_bound + 1e-15
    # Two recurrent classes ({1}, {2}) with gains 3 and 2: no relative values of one gain.
    assert rvi.unichain is False and np.isnan(rvi.gain) and np.all(np.isnan(rvi.V))
    assert len(rvi.V) == 3


def test_relative_value_iteration_reports_the_cap():
    np.random.seed(3)
    P, R3 = mdptoolbox.example.rand(6, 2)
    rvi = mdp.RelativeValueIteration(P, R3, epsilon=1e-14, max_iter=1)
    rvi.run()
    assert not rvi.converged
    g = max(stationary_gain(P, expected_reward(P, R3), np.array(pi))
            for pi in itertools.product(range(2), repeat=6))
    # Not converged, yet the enclosure it reports still holds the optimum.
    assert rvi.average_reward - rvi.error_bound - 1e-12 <= g <= rvi.average_reward + rvi.error_bound + 1e-12


def test_q_learning_is_seeded_and_model_free():
    P, R = mdptoolbox.example.small()
    runs = []
    for seed in (3, 3, 4):
        ql = mdp.QLearning(P, R, 0.9, n_iter=20000, seed=seed)
        ql.run()
        runs.append(ql.Q.copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    np.random.seed(1)
    a = mdp.QLearning(P, R, 0.9)
    a.run()
    np.random.seed(1)
    b = mdp.QLearning(P, R, 0.9)
    b.run()
    np.testing.assert_array_equal(a.Q, b.Q)
    assert len(a.mean_discrepancy) == 100 and a.Q.shape == (2, 2)


def test_q_learning_learns_a_deterministic_chain():
    # Deterministic transitions and rewards: the learned Q approaches Q* = R + g P V*.
    S = 4
    P = np.zeros((2, S, S))
    P[0, np.arange(S), (np.arange(S) + 1) % S] = 1   # advance
    P[1, np.arange(S), 0] = 1                        # reset
    R = np.zeros((S, 2))
    R[S - 1, 0] = 1.0
    R[:, 1] = 0.1
    ql = mdp.QLearning(P, R, 0.5, n_iter=200000, seed=2)
    ql.run()
    pi = mdp.PolicyIteration(P, R, 0.5)
    pi.run()
    q_star = R + 0.5 * np.einsum("ast,t->sa", P, np.array(pi.V))
    assert np.max(np.abs(ql.Q - q_star)) < 0.05 * np.abs(q_star).max()
    assert ql.policy == pi.policy


def test_q_learning_rewards_per_transition():
    # Two identical states, each successor equally likely; the reward is +2 on reaching state
    # 0 and -2 on reaching state 1, so every expected reward and Q* are 0. The learner sees
    # the sampled rewards R[a][s, s'] (a learner reading R[a][s, s] would see +2 in state 0).
    P = np.full((1, 2, 2), 0.5)
    R3 = np.array([[[2.0, -2.0], [2.0, -2.0]]])
    ql = mdp.QLearning(P, R3, 0.5, n_iter=100000, seed=0)
    ql.run()
    assert np.max(np.abs(ql.Q)) < 0.5  # the misread rewards would give Q near +2 and -2


def test_q_learning_with_persistence_keeps_the_held_factor():
    P, R = mdptoolbox.example.forest()
    ql = mdp.QLearning(P, R, 0.9, n_iter=3000, seed=1, persistence=2)
    ql.run()
    assert [q.shape for q in ql.Q_tables] == [(3, 1, 2), (3, 2, 2)]
    held = ql.Q_tables[1]
    for x in range(2):  # at phase 1 only the held action x is allowed
        assert np.all(np.isneginf(held[:, x, 1 - x])) and np.all(np.isfinite(held[:, x, x]))


def test_undiscounted_inputs():
    P, R = mdptoolbox.example.forest()
    for cls in (mdp.ValueIteration, mdp.PolicyIteration, mdp.ValueIterationGS, mdp.LP,
                mdp.PolicyIterationModified):
        for discount in (None, 1, 1.0):
            with pytest.raises(ValueError, match="discounted problems"):
                cls(P, R, discount)
    fh = mdp.FiniteHorizon(P, R, None, 2)
    fh.run()
    assert fh.discount == 1.0
    with pytest.raises(ValueError, match="a discount is needed"):  # the model is undiscounted
        apsolve.solve(fh.model)
    ql = mdp.QLearning(P, R, 1, n_iter=100, seed=0)
    ql.run()


@pytest.mark.parametrize("cls,args", [
    (mdp.PolicyIteration, (0.9,)), (mdp.PolicyIterationModified, (0.9,)),
    (mdp.ValueIteration, (0.9,)), (mdp.ValueIterationGS, (0.9,)), (mdp.LP, (0.9,)),
    (mdp.QLearning, (0.9,)), (mdp.FiniteHorizon, (0.9, 4)), (mdp.RelativeValueIteration, ())])
def test_every_class_takes_persistence(cls, args):
    P, R = mdptoolbox.example.forest(S=4)
    solver = cls(P, R, *args, persistence=3)
    assert solver.model.period == 3
    solver.run()
    assert len(solver.policy) == 4
    if cls in (mdp.PolicyIteration, mdp.LP):
        np.testing.assert_allclose(solver.V, persistent_optimum(P, R, 0.9, [2], [3]),
                                   rtol=1e-12, atol=0)


def test_horizon_options_are_for_cumulative_reward_only():
    P, R = mdptoolbox.example.forest()
    m = mdp.FiniteHorizon(P, R, 0.9, 3).model
    for prop in ('Rmax=? [ LRA ]', 'Pmax=? [ F<=3 "init" ]'):
        with pytest.raises(ValueError, match=r"apply to R\[C<=k\] only"):
            apsolve._apsolve.check(m, prop, discount=0.5)
    with pytest.raises(ValueError, match=r"one value per state \(3\)"):
        apsolve._apsolve.check(m, 'Rmax=? [ C<=3 ]', terminal=[1.0])
    plain = apsolve._apsolve.check(m, 'Rmax=? [ C<=3 ]')
    assert "step_values" not in plain


def test_ap_pi_classes_take_elimination():
    np.random.seed(11)
    P, R3 = mdptoolbox.example.rand(40, 4)
    for cls, args in ((mdp.PolicyIteration, ()), (mdp.PolicyIterationModified, (1e-6,)),
                      (mdp.LP, ())):
        runs = {}
        for e in (None, False, True):
            solver = cls(P, R3, 0.95, *args, elimination=e)
            solver.run()
            runs[e] = solver
        # None takes the library's default (off); True skips entries, same optimum.
        assert runs[None].result.eliminated_entries == runs[False].result.eliminated_entries == 0
        assert runs[True].result.eliminated_entries > 0, cls.__name__
        tol = runs[True].result.error_bound + runs[False].result.error_bound + 1e-12
        assert np.max(np.abs(np.array(runs[True].V) - np.array(runs[False].V))) <= tol
    with pytest.raises(TypeError):
        mdp.ValueIteration(P, R3, 0.95, elimination=True)  # AP-VI has no improvement step


def test_value_iteration_forest_at_096_as_documented():
    # docs/python.md: both stop after 4 iterations; AP-VI's V is within 3e-13 of V*, where
    # pymdptoolbox documents (5.93, 9.39, 13.39), about 69 below it.
    P, R = mdptoolbox.example.forest()
    vi = mdp.ValueIteration(P, R, 0.96)
    vi.run()
    v_star = best_stationary(P, R, 0.96)
    assert vi.iter == 4 and vi.policy == (0, 0, 0) and vi.converged
    assert np.max(np.abs(np.array(vi.V) - v_star)) <= 3e-13
    np.testing.assert_allclose(v_star, [74.6496, 78.1056, 82.1056], rtol=0, atol=1e-10)
    assert np.min(v_star - np.array([5.93215488, 9.38815488, 13.38815488])) > 68


def test_check_returns_the_lra_policys_relative_values():
    # docs/python.md, "Properties": forest, undiscounted, with a label.
    P, R = mdptoolbox.example.forest()
    m = apsolve.model(P, R, None, labels={"old": [2]})
    c = apsolve.check(m, 'Pmax=? [ F<=2 "old" ]')
    assert abs(c.result - 0.81) <= 1e-15
    np.testing.assert_allclose(c.values, [0.81, 0.9, 1.0], rtol=0, atol=1e-15)
    assert c.recurrent_classes is None and c.policy_gain is None and c.relative_values is None
    c = apsolve.check(m, "Rmax=? [ LRA ]")
    policy = c.policy[0][:, 0].astype(int)
    g, h = stationary_relative_values(P, R, policy)  # normalised h[S-1] = g; here h[0] = 0
    assert c.recurrent_classes == 1 and abs(c.policy_gain - g) <= 1e-14
    assert c.bounds[0] <= c.policy_gain <= c.bounds[1]
    np.testing.assert_allclose(c.relative_values, h - h[0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(c.relative_values, [0.0, 3.6, 7.6], rtol=0, atol=1e-13)
