"""Tabular Q-learning from simulated transitions (mdptoolbox's QLearning).

Model-free: the learner sees only sampled (state, action, reward, next state). The
simulator draws the next state from the model's CSR row of (s, a) and the reward the user's
R gives that transition (per successor when R is, otherwise R(s, a)). Under persistence
the learner's state is (phase t, s, x), x the values of the factors fixed at t (the
library's Model.fixed_parts), and it chooses only among the joint actions that keep them.

The schedule is pymdptoolbox's documented one: a fresh uniformly random start state (at
phase 0) every 100 transitions; the greedy action with probability 1 - 1/log(n + 2), else a
uniformly random allowed action; the step size 1/sqrt(n + 2).
"""
import math

import numpy as np


def q_learning(model, transition_reward, discount, n_iter, rng):
    """Returns (Q tables per phase, each (S, X_t, A) with -inf where not allowed,
    mean_discrepancy: the mean |dQ| of each block of 100 updates)."""
    S, A, L = model.num_states, model.num_actions, model.period
    indptr = np.asarray(model.indptr, dtype=np.int64)
    columns = np.asarray(model.indices, dtype=np.int64)
    cumulative = np.cumsum(np.asarray(model.data))
    fixed = [np.asarray(model.fixed_parts(t), dtype=np.int64) for t in range(L)]
    allowed = [[np.flatnonzero(f == x) for x in range(int(f.max()) + 1)] for f in fixed]
    Q = []
    for t in range(L):
        q = np.full((S, len(allowed[t]), A), -np.inf)
        for x, acts in enumerate(allowed[t]):
            q[:, x, acts] = 0.0
        Q.append(q)
    mean_discrepancy, block = [], []
    s, t, x = int(rng.randint(0, S)), 0, 0
    for n in range(1, n_iter + 1):
        if n % 100 == 0:
            s, t, x = int(rng.randint(0, S)), 0, 0
        acts = allowed[t][x]
        if rng.random_sample() < 1 - 1 / math.log(n + 2):
            a = int(np.argmax(Q[t][s, x]))
        else:
            a = int(acts[rng.randint(0, len(acts))])
        row = s * A + a
        lo, hi = indptr[row], indptr[row + 1]
        base = cumulative[lo - 1] if lo > 0 else 0.0
        u = base + rng.random_sample() * (cumulative[hi - 1] - base)
        j = min(int(np.searchsorted(cumulative[lo:hi], u, side="right")), hi - lo - 1)
        s_next = int(columns[lo + j])
        r = transition_reward(s, a, s_next)
        t_next = (t + 1) % L
        x_next = int(fixed[t_next][a])
        delta = r + discount * Q[t_next][s_next, x_next].max() - Q[t][s, x, a]
        dQ = delta / math.sqrt(n + 2)
        Q[t][s, x, a] += dQ
        block.append(abs(dQ))
        if len(block) == 100:
            mean_discrepancy.append(float(np.mean(block)))
            block = []
        s, t, x = s_next, t_next, x_next
    return Q, mean_discrepancy
