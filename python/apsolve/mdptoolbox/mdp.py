"""pymdptoolbox's solver classes on apsolve's solvers.

Same constructor arguments, ``run()``, and the attributes scripts read: ``V`` and ``policy``
(tuples), ``iter``, ``time``. Added: ``persistence=`` (one integer for the single action factor,
or a factor list [(name, values, persistence), ...] whose joint actions are P's actions),
``result`` (the full apsolve.Result: L-periodic policy, certified error_bound, status) and
``converged``. With persistence the optimal policy is L-periodic; ``policy`` is its phase-0
decision per state and ``result.policy`` the whole policy.

Where pymdptoolbox's documented behaviour differs, apsolve's rules hold:
- epsilon is what pymdptoolbox's documentation promises: the returned V is within epsilon of
  the optimum (a certified bound, ``result.error_bound``), for every solver. pymdptoolbox's
  value iteration may stop farther away.
- max_iter is never overridden (pymdptoolbox's ValueIteration replaces it by its own
  estimate). Reaching it leaves ``converged`` False and ``result.status`` "iteration limit reached".
- discount must satisfy 0 <= discount < 1 (the model format's rule).
- The evaluation is the library's certified one: ``eval_type``, ``policy0`` and
  ``initial_value`` are accepted for compatibility and do not change the answer.
"""
import time as _time

from .. import _model, _solve

__all__ = ["MDP", "PolicyIteration", "PolicyIterationModified", "ValueIteration"]


class MDP:
    """What the solvers share: the model built from (P, R), run(), V, policy, iter, time."""

    def __init__(self, transitions, reward, discount, epsilon, max_iter, persistence=None,
                 skip_check=False):
        if isinstance(persistence, (list, tuple)):
            factors, single = persistence, None
        else:
            factors, single = None, persistence
        self.model = _model.model(transitions, reward, discount, factors=factors,
                                  persistence=single)
        self.discount = discount
        self.epsilon = epsilon
        self.max_iter = max_iter
        self.S = self.model.num_states
        self.A = self.model.num_actions
        self.skip_check = skip_check  # the arrays are always checked
        self.verbose = False
        self.V = None
        self.policy = None
        self.iter = 0
        self.time = None
        self.result = None
        self.converged = False

    def setSilent(self):
        self.verbose = False

    def setVerbose(self):
        self.verbose = True

    def _run(self, method, tolerance, max_iterations):
        start = _time.time()
        r = _solve.solve(self.model, method=method, tolerance=tolerance,
                         max_iterations=max_iterations)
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


class PolicyIteration(MDP):
    """Policy iteration (AP-PI): run() finds the optimal policy; V is certified within 1e-8.

    policy0, eval_type: accepted; AP-PI starts from its own initial policy and evaluates by
    certified sweeps (the optimum does not depend on either).
    """

    def __init__(self, transitions, reward, discount, policy0=None, max_iter=1000, eval_type=0,
                 skip_check=False, persistence=None):
        super().__init__(transitions, reward, discount, None, max_iter, persistence, skip_check)
        self.policy0 = policy0
        self.eval_type = eval_type

    def run(self):
        self._run("ap-pi", 1e-8, self.max_iter)


class PolicyIterationModified(MDP):
    """Modified policy iteration: AP-PI with partial (sweep) evaluation, V within epsilon."""

    def __init__(self, transitions, reward, discount, epsilon=0.01, max_iter=10, skip_check=False,
                 persistence=None):
        super().__init__(transitions, reward, discount, epsilon, max_iter, persistence, skip_check)

    def run(self):
        self._run("ap-pi", self.epsilon, self.max_iter)


class ValueIteration(MDP):
    """Value iteration (AP-VI): V within epsilon of the optimum, at most max_iter iterations
    (for L > 1 an iteration is one cycle of L backups). initial_value: accepted, not used."""

    def __init__(self, transitions, reward, discount, epsilon=0.01, max_iter=1000,
                 initial_value=0, skip_check=False, persistence=None):
        super().__init__(transitions, reward, discount, epsilon, max_iter, persistence, skip_check)
        self.initial_value = initial_value

    def run(self):
        self._run("ap-vi", self.epsilon, self.max_iter)
