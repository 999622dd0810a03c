"""Finite-horizon backward induction and average-reward relative value iteration, in numpy,
for mdptoolbox's FiniteHorizon and RelativeValueIteration.

INTERIM: the C++ library has no finite-horizon or average-reward solver yet; the property
solvers (finite horizon C<=k, long-run average) will replace this module. Until then these
two functions are the only backups that do not run in the library. They read the model's
own row-grouped CSR arrays and take the persistence schedule from the library
(Model.fixed_parts), so they apply the same rules as every other solver: at stage n (phase
n mod L) the state is (s, x), x the values of the factors fixed at that phase, and the
choice is among the joint actions whose fixed part is x.
"""
import numpy as np


class _Backup:
    """One Bellman backup across a phase boundary on the model's CSR rows."""

    def __init__(self, model):
        self.S, self.A, self.L = model.num_states, model.num_actions, model.period
        indptr = np.asarray(model.indptr, dtype=np.int64)
        self.starts = indptr[:-1]
        self.columns = np.asarray(model.indices, dtype=np.int64)
        self.data = np.asarray(model.data)
        self.reward = np.asarray(model.reward).reshape(self.S, self.A)
        self.entry_action = np.repeat(np.arange(self.S * self.A) % self.A, np.diff(indptr))
        self.fixed = [np.asarray(model.fixed_parts(t), dtype=np.int64) for t in range(self.L)]
        # actions[t][x]: the joint actions whose fixed part at phase t is x.
        self.actions = [[np.flatnonzero(f == x) for x in range(int(f.max()) + 1)]
                        for f in self.fixed]

    def __call__(self, phase, V_next, discount):
        """(V, policy), each (S, X_phase), from V_next (S, X_{phase+1}) of the next stage."""
        nxt = self.fixed[(phase + 1) % self.L]
        future = V_next[self.columns, nxt[self.entry_action]]
        expect = np.add.reduceat(self.data * future, self.starts).reshape(self.S, self.A)
        Q = self.reward + discount * expect
        tables = self.actions[phase % self.L]
        V = np.empty((self.S, len(tables)))
        policy = np.empty((self.S, len(tables)), dtype=np.int64)
        for x, acts in enumerate(tables):
            best = Q[:, acts].argmax(axis=1)  # the first maximiser, as numpy.argmax
            policy[:, x] = acts[best]
            V[:, x] = Q[np.arange(self.S), policy[:, x]]
        return V, policy


def finite_horizon(model, N, discount, h=None):
    """Backward induction over N stages: (V tables N+1, policy tables N), stage n's tables
    (S, X_n) at phase n mod L; V_N = h (default 0). Exact up to rounding."""
    backup = _Backup(model)
    terminal = np.zeros(backup.S) if h is None else np.asarray(h, dtype=float).reshape(backup.S)
    V = [None] * (N + 1)
    policy = [None] * N
    V[N] = np.repeat(terminal[:, None], len(backup.actions[N % backup.L]), axis=1)
    for n in range(N - 1, -1, -1):
        V[n], policy[n] = backup(n % backup.L, V[n + 1], discount)
    return V, policy


def relative_value_iteration(model, epsilon, max_iter):
    """Average reward of the best L-periodic policy by relative value iteration on the
    L-step cycle from phase 0.

    Each iteration applies one cycle U -> T_cycle(U). For any U, min_s (T_cycle U - U)(s) / L
    <= g* <= max_s (T_cycle U - U)(s) / L (every state, multichain models too), so stopping
    when that span is below epsilon certifies the midpoint within epsilon / 2. Returns
    (gain, bound, U, policy tables of the L phases, iterations, converged).
    """
    backup = _Backup(model)
    U = np.zeros(backup.S)
    for k in range(1, max_iter + 1):
        W, tables = U[:, None], [None] * backup.L
        for t in range(backup.L - 1, -1, -1):
            W, tables[t] = backup(t, W, 1.0)
        diff = W[:, 0] - U
        low, high = diff.min() / backup.L, diff.max() / backup.L
        U = W[:, 0] - W[-1, 0]
        if high - low < epsilon:
            return (low + high) / 2, (high - low) / 2, U, tables, k, True
    return (low + high) / 2, (high - low) / 2, U, tables, max_iter, False
