"""pymdptoolbox's solver classes on apsolve's solvers.

Same constructor arguments, ``run()``, and the attributes scripts read: ``P``, ``R`` (per
action), ``V`` and ``policy``, ``iter``, ``time``. Added to every class: ``persistence=``
(one integer for the single action factor, or a factor list [(name, values, persistence),
...] whose joint actions are P's actions) and ``model``; the discounted solvers add
``result`` (the apsolve.Result: L-periodic policy, certified error_bound, status) and
``converged``. With persistence the optimal policy is L-periodic; ``policy`` is its phase-0
decision per state and ``result.policy`` the whole policy.

Where pymdptoolbox's documented behaviour differs, apsolve's rules hold (docs/python.md
lists every difference):
- epsilon is what pymdptoolbox's documentation promises: the returned V is within epsilon
  of the optimum (a certified bound, ``result.error_bound``). pymdptoolbox's value iteration
  may stop farther away, and iteration counts differ.
- PolicyIteration's and LP's V is the exact value of the returned policy (a sparse LU
  solve, UMFPACK), not an approximation.
- max_iter is never overridden (pymdptoolbox's ValueIteration replaces it by its own
  estimate). Reaching it leaves ``converged`` False and ``result.status`` "iteration limit
  reached".
- The discounted solvers need 0 <= discount < 1 (the model format's rule); discount 1 or
  None is for FiniteHorizon, RelativeValueIteration and QLearning.
- By default (skip_check=False) the arrays go through ``util.check`` first, which raises
  pymdptoolbox's exceptions (``mdptoolbox.error``, also ValueErrors); everything, and
  everything when skip_check=True, is then checked by the library, whose ValueError names
  the array index.
"""
import time as _time
import warnings as _warnings

import numpy as _np

from .. import _apsolve, _model, _solve
from . import _qlearning, util

__all__ = ["MDP", "FiniteHorizon", "LP", "PolicyIteration", "PolicyIterationModified",
           "QLearning", "RelativeValueIteration", "ValueIteration", "ValueIterationGS"]


def _undiscounted(discount):
    return discount is None or float(discount) == 1.0


class MDP:
    """What the solvers share: the model built from (P, R), V, policy, iter, time, P and R
    (tuples per action: P[a] as given, R[a] the expected reward (S,) of action a)."""

    _discounted = False  # True: the class solves the discounted objective (0 <= discount < 1)

    def __init__(self, transitions, reward, discount, epsilon, max_iter, skip_check=False,
                 persistence=None):
        if self._discounted and _undiscounted(discount):
            raise ValueError(f"{type(self).__name__} solves discounted problems: discount must "
                             f"satisfy 0 <= discount < 1, got {discount}; FiniteHorizon, "
                             "RelativeValueIteration and QLearning take undiscounted ones")
        if not skip_check:
            util.check(transitions, reward)
        if isinstance(persistence, (list, tuple)):
            factors, single = persistence, None
        else:
            factors, single = None, persistence
        model_discount = None if _undiscounted(discount) else discount  # None: undiscounted
        self.model = _model.model(transitions, reward, model_discount, factors=factors,
                                  persistence=single)
        self.discount = 1.0 if _undiscounted(discount) else float(discount)
        self.epsilon = epsilon
        self.max_iter = max_iter
        self.S = self.model.num_states
        self.A = self.model.num_actions
        items = _model.per_action(transitions)
        self.P = tuple(items) if items is not None else tuple(transitions[a]
                                                              for a in range(self.A))
        rewards = _np.asarray(self.model.reward).reshape(self.S, self.A)
        self.R = tuple(rewards[:, a].copy() for a in range(self.A))
        self.skip_check = skip_check
        self.verbose = False
        self.V = None
        self.policy = None
        self.iter = 0
        self.time = None
        self.result = None
        self.converged = False

    def run(self):
        raise NotImplementedError("You should create a run() method.")

    def setSilent(self):
        self.verbose = False

    def setVerbose(self):
        self.verbose = True

    def _run(self, method, tolerance, max_iterations, **options):
        if max_iterations is not None:
            options["max_iterations"] = max_iterations
        start = _time.time()
        r = _solve.solve(self.model, method=method, tolerance=tolerance, **options)
        self.time = _time.time() - start
        self.result = r
        self.converged = r.converged
        self.V = tuple(r.values.tolist())
        self.policy = tuple(r.policy[0][:, 0].tolist())
        self.iter = r.iterations
        if self.verbose:
            print(f"  {r.method}: {r.status} after {r.iterations} iteration(s); "
                  f"certified max_s |V - V*| <= {r.error_bound:.3g}")

    def __repr__(self):
        return f"<{type(self).__name__} {self.model!r}>"


def _check_policy0(policy0, S, A):
    p = _np.asarray(policy0)
    if p.shape not in ((S,), (S, 1), (1, S)) or p.dtype.kind not in "iu" and not (
            p.dtype.kind == "f" and _np.all(_np.mod(p, 1) == 0)):
        raise ValueError("'policy0' must be a vector of S integers, one action per state")
    p = p.reshape(S).astype(_np.int64)
    if _np.any(p < 0) or _np.any(p >= A):
        raise ValueError(f"'policy0' must hold actions from 0 to A-1 = {A - 1}")
    return p


class PolicyIteration(MDP):
    """Policy iteration (AP-PI). V is the exact value of the optimal policy: with eval_type
    0 or "matrix" (the default) every evaluation is a sparse LU solve (UMFPACK), as
    pymdptoolbox's linear solve; 1 or "iterative" evaluates by certified sweeps (V within
    1e-8). policy0 is checked (S actions) but AP-PI starts from its own initial policy; the
    optimum does not depend on it. iter counts improvements. elimination: AP-PI's action
    elimination, True or False (None: the library's default, apsolve.solve's)."""

    _discounted = True

    def __init__(self, transitions, reward, discount, policy0=None, max_iter=1000, eval_type=0,
                 skip_check=False, persistence=None, elimination=None):
        super().__init__(transitions, reward, discount, None, max_iter, skip_check, persistence)
        self.elimination = elimination
        self.policy0 = None if policy0 is None else _check_policy0(policy0, self.S, self.A)
        # Before run(), as in pymdptoolbox: policy0, or the best immediate reward; V zero.
        self.policy = (self.policy0 if self.policy0 is not None
                       else _np.argmax(_np.stack(self.R, axis=1), axis=1))
        self.V = _np.zeros(self.S)
        if eval_type in (0, "matrix"):
            self.eval_type = "matrix"
        elif eval_type in (1, "iterative"):
            self.eval_type = "iterative"
        else:
            raise ValueError("'eval_type' should be '0' for matrix evaluation or '1' for "
                             "iterative evaluation. The strings 'matrix' and 'iterative' can "
                             "also be used.")

    def run(self):
        evaluation = "direct" if self.eval_type == "matrix" else "sweeps"
        self._run("ap-pi", 1e-8, self.max_iter, evaluation=evaluation,
                  elimination=self.elimination)


class PolicyIterationModified(MDP):
    """Modified policy iteration: AP-PI with partial (sweep) evaluation, V within epsilon.
    max_iter caps the improvements (pymdptoolbox: the sweeps of each evaluation). elimination:
    as PolicyIteration's."""

    _discounted = True

    def __init__(self, transitions, reward, discount, epsilon=0.01, max_iter=10, skip_check=False,
                 persistence=None, elimination=None):
        super().__init__(transitions, reward, discount, epsilon, max_iter, skip_check, persistence)
        self.elimination = elimination

    def run(self):
        self._run("ap-pi", self.epsilon, self.max_iter, evaluation="sweeps",
                  elimination=self.elimination)


class ValueIteration(MDP):
    """Value iteration (AP-VI): V within epsilon of the optimum, at most max_iter iterations
    (for L > 1 an iteration is one cycle of L backups). initial_value: accepted, not used."""

    _discounted = True

    def __init__(self, transitions, reward, discount, epsilon=0.01, max_iter=1000,
                 initial_value=0, skip_check=False, persistence=None):
        super().__init__(transitions, reward, discount, epsilon, max_iter, skip_check, persistence)
        self.initial_value = initial_value
        self.V = _np.zeros(self.S)  # before run(), as in pymdptoolbox

    def run(self):
        self._run("ap-vi", self.epsilon, self.max_iter)


class ValueIterationGS(ValueIteration):
    """Gauss-Seidel value iteration's interface on AP-VI (the library's value iteration
    updates all states together): V within epsilon of the optimum, certified. max_iter=None
    (pymdptoolbox: 10, replaced by its own estimate) leaves the cap to the library; a number
    is honoured. initial_value: accepted, not used."""

    def __init__(self, transitions, reward, discount, epsilon=0.01, max_iter=None,
                 initial_value=0, skip_check=False, persistence=None):
        super().__init__(transitions, reward, discount, epsilon, max_iter, initial_value,
                         skip_check, persistence)


class LP(MDP):
    """The linear program's solution (min sum V subject to V >= R_a + discount P_a V), found
    exactly without an LP solver (pymdptoolbox needs cvxopt): its unique solution is V*, which
    AP-PI with exact evaluation (UMFPACK) computes, with the optimal policy. elimination: as
    PolicyIteration's."""

    _discounted = True

    def __init__(self, transitions, reward, discount, skip_check=False, persistence=None,
                 elimination=None):
        super().__init__(transitions, reward, discount, None, None, skip_check, persistence)
        self.elimination = elimination

    def run(self):
        self._run("ap-pi", 1e-8, None, evaluation="direct", elimination=self.elimination)


class QLearning(MDP):
    """Q-learning from n_iter simulated transitions (model-free; see _qlearning.py).

    seed: None draws from numpy.random (so numpy.random.seed(k) makes runs reproducible, as
    pymdptoolbox documents), an integer from its own numpy.random.RandomState(seed). n_iter
    may be any positive count (pymdptoolbox requires at least 10000). Q is the (S, A) table
    at phase 0 (Q_tables: every phase, (S, X_t, A)); V and policy are read from it;
    mean_discrepancy is the mean |dQ| per block of 100 updates. No certificate: learning is
    not a solve, and converged stays False (compare with PolicyIteration's exact V).
    """

    def __init__(self, transitions, reward, discount, n_iter=10000, skip_check=False,
                 persistence=None, seed=None):
        super().__init__(transitions, reward, discount, None, None, skip_check, persistence)
        self.max_iter = int(n_iter)
        if self.max_iter < 1:
            raise ValueError(f"'n_iter' must be a positive number of transitions, got {n_iter}")
        self.seed = seed
        self._reward_of = _transition_reward(reward, self.model)
        self.Q = _np.zeros((self.S, self.A))
        self.mean_discrepancy = []

    def run(self):
        rng = _np.random if self.seed is None else _np.random.RandomState(self.seed)
        start = _time.time()
        tables, self.mean_discrepancy = _qlearning.q_learning(
            self.model, self._reward_of, self.discount, self.max_iter, rng)
        self.time = _time.time() - start
        self.Q_tables = tables
        self.Q = tables[0][:, 0, :].copy()
        self.V = tuple(self.Q.max(axis=1).tolist())
        self.policy = tuple(int(a) for a in self.Q.argmax(axis=1))
        self.iter = self.max_iter


def _transition_reward(reward, model):
    """(s, a, s') -> reward of that transition, from the user's R layout."""
    S, A = model.num_states, model.num_actions
    items = _model.per_action(reward)
    if items is None and _np.ndim(reward) == 3 and not hasattr(reward, "tocsr"):
        items = list(_np.asarray(reward))
    if items is not None and len(items) == A and any(
            _np.ndim(r) or hasattr(r, "tocsr") for r in items):
        def dense(r):
            if hasattr(r, "tocsr"):
                return r.toarray() if r.shape != (S, S) else r.tocsr()
            return _np.broadcast_to(_np.asarray(r, dtype=float), (S, S))
        per = [dense(r) for r in items]
        return lambda s, a, s2: float(per[a][s, s2])
    expected = _np.asarray(model.reward).reshape(S, A)
    return lambda s, a, s2: float(expected[s, a])


class FiniteHorizon(MDP):
    """Backward induction over N stages: the library's R[C<=N] solver (apsolve.check's
    backward induction) with pymdptoolbox's per-stage discount and terminal reward h. Exact
    up to rounding, no iteration.

    discount: in (0, 1], or None for 1. h: terminal reward (S,), default 0. V is (S, N+1)
    and policy (S, N) as pymdptoolbox lays them out (V[:, n], policy[:, n]: stage n). With
    persistence a stage whose phase fixes some factors has one value per state and held
    values x: V_tables[n] (S, X_n) and policy_tables[n] hold them (x as in apsolve.Result's
    policy), and the (S, N+1) / (S, N) arrays hold NaN / -1 at those stages.
    """

    def __init__(self, transitions, reward, discount, N, h=None, skip_check=False,
                 persistence=None):
        self.N = int(N)
        if self.N <= 0:
            raise ValueError(f"N must be a positive number of stages, got {N}")
        super().__init__(transitions, reward, discount, None, None, skip_check, persistence)
        if self.discount <= 0:
            raise ValueError(f"discount must be in (0, 1] (None: 1), got {discount}")
        self.h = None if h is None else _np.asarray(h, dtype=float)
        if self.h is not None and self.h.size != self.S:
            raise ValueError(f"h must hold one terminal reward per state ({self.S}), "
                             f"got shape {self.h.shape}")
        del self.iter
        self.V = _np.zeros((self.S, self.N + 1))
        self.policy = _np.empty((self.S, self.N), dtype=int)

    def run(self):
        start = _time.time()
        d = _apsolve.check(self.model, f"Rmax=? [ C<={self.N} ]", discount=self.discount,
                           terminal=None if self.h is None else self.h.reshape(-1).tolist(),
                           step_values=True)
        self.V_tables = d["step_values"]
        self.policy_tables = [table.astype(_np.int64) for table in d["step_policy"]]
        for n, table in enumerate(self.V_tables):
            self.V[:, n] = table[:, 0] if table.shape[1] == 1 else _np.nan
        self.V[:, self.N] = self.V_tables[self.N][:, 0]  # h, whatever is held
        for n, table in enumerate(self.policy_tables):
            self.policy[:, n] = table[:, 0] if table.shape[1] == 1 else -1
            if self.verbose:
                print(f"stage: {n}, policy: {self.policy[:, n].tolist()}")
        self.converged = True
        self.time = _time.time() - start


class RelativeValueIteration(MDP):
    """Average reward: the library's long-run average solver (apsolve.check's R[LRA]:
    relative value iteration on each end component, made aperiodic, then interval iteration
    to reach them), certified for every model, multichain and periodic ones included.

    average_reward is the optimum at the model's initial distribution (state 0) within
    ``error_bound`` <= epsilon, certified: the returned policy's exact gain where its chain is
    unichain and that gain lies in the library's enclosure [lo, hi] of the optimum
    (error_bound = max(hi - gain, gain - lo); exact when the policy is optimal, as it is on
    pymdptoolbox's examples), else the middle of the enclosure (error_bound its half-width).
    max_iter caps the sweeps of each iterative phase, and reaching it leaves ``converged``
    False. ``gains`` holds each state's optimal average reward (enclosure middles).

    V holds the relative values as pymdptoolbox normalises them: V = h - h[S-1] + gain, where
    gain and h solve h + gain = R_pi + P_pi h for the returned policy's chain (exact, one
    sparse LU solve in the library), so V[S-1] == gain, the policy's exact average reward.
    pymdptoolbox's V is its last iterate, an approximation of the same. This needs the chain
    to be unichain (one recurrent class; ``unichain``): on a multichain chain h is not fixed by
    one gain, V and gain are NaN and run() warns (RuntimeWarning; use ``gains``). With
    persistence the chain is over (phase, state, held values), the average per step, V the
    phase-0 relative values, and policy_tables the L-periodic policy; iter counts sweeps.
    """

    def __init__(self, transitions, reward, epsilon=0.01, max_iter=1000, skip_check=False,
                 persistence=None):
        super().__init__(transitions, reward, None, epsilon, max_iter, skip_check, persistence)
        if not epsilon > 0:
            raise ValueError(f"epsilon must be positive, got {epsilon}")
        if int(max_iter) < 1:
            raise ValueError(f"max_iter must be positive, got {max_iter}")
        self.V = _np.zeros(self.S)  # before run(), as in pymdptoolbox
        self.gain = 0.0
        self.average_reward = None
        self.error_bound = None
        self.gains = None
        self.unichain = None

    def run(self):
        start = _time.time()
        d = _apsolve.check(self.model, "Rmax=? [ LRA ]", tolerance=float(self.epsilon),
                           max_iterations=int(self.max_iter))
        low, high = d["bounds"]
        self.average_reward = float(d["result"])
        self.error_bound = (high - low) / 2
        self.gains = tuple(d["values"].tolist())
        self.unichain = d["recurrent_classes"] == 1 and d["relative_values"] is not None
        if self.unichain:
            h = d["relative_values"]
            self.gain = float(d["policy_gain"])
            self.V = tuple((h - h[self.S - 1] + self.gain).tolist())
            if low <= self.gain <= high:  # exact where the policy is optimal, still certified
                self.average_reward = self.gain
                self.error_bound = max(high - self.gain, self.gain - low)
        else:
            self.gain = float("nan")
            self.V = (float("nan"),) * self.S
            why = (f"has {d['recurrent_classes']} recurrent classes, so its relative values are "
                   "not determined by one gain" if d["recurrent_classes"] != 1 else
                   "gave a numerically singular system")
            _warnings.warn(f"RelativeValueIteration: the optimal policy's chain {why}: V is NaN; "
                           "gains holds each state's optimal average reward", RuntimeWarning,
                           stacklevel=2)
        self.policy_tables = [table.astype(_np.int64) for table in d["policy"]]
        self.policy = tuple(int(a) for a in self.policy_tables[0][:, 0])
        self.iter = d["iterations"]
        self.converged = d["converged"]
        self.time = _time.time() - start
        if self.verbose:
            print(f"  average reward {self.average_reward} +- {self.error_bound:.3g} after "
                  f"{self.iter} sweep(s)")
