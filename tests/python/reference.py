"""An independent dense solver in numpy, written without the library: value iteration on the
augmented state (phase t, state s, previous joint action), where factor k may change only at
phases t with t mod c_k == 0 (Definition 1, Eq. 4), and a plain linear-algebra evaluation."""
import math

import numpy as np


def executed_actions(sizes, persistence):
    """exe[t, prev, proposal]: the joint action executed at phase t (mixed radix, first factor
    most significant)."""
    A = math.prod(sizes)
    L = math.lcm(*persistence)
    strides = [math.prod(sizes[k + 1:]) for k in range(len(sizes))]
    digits = np.array([[(a // strides[k]) % sizes[k] for k in range(len(sizes))] for a in range(A)])
    exe = np.zeros((L, A, A), dtype=int)
    for t in range(L):
        free = np.array([t % c == 0 for c in persistence])
        for prev in range(A):
            for prop in range(A):
                d = np.where(free, digits[prop], digits[prev])
                exe[t, prev, prop] = int(sum(int(d[k]) * strides[k] for k in range(len(sizes))))
    return exe


def persistent_optimum(P, R, discount, sizes, persistence, tol=1e-13):
    """P (A, S, S), R (S, A): the optimal values V*(s) at phase 0."""
    A, S, _ = P.shape
    exe = executed_actions(sizes, persistence)
    L = exe.shape[0]
    V = np.zeros((L, S, A))  # V[t][s, prev]
    while True:
        old = V.copy()
        for t in reversed(range(L)):
            nxt = V[(t + 1) % L]  # (S', executed action)
            q = R + discount * np.einsum("bsu,ub->sb", P, nxt)  # q[s, executed b]
            V[t] = np.max(q[:, exe[t]], axis=2)  # over proposals, for each prev
        if np.max(np.abs(V - old)) * discount / (1 - discount) < tol:
            return V[0][:, 0]


def stationary_value(P, R, discount, policy):
    """V of a stationary deterministic policy without persistence: (I - gamma P_pi) V = R_pi."""
    S = P.shape[1]
    Ppi = P[policy, np.arange(S), :]
    Rpi = R[np.arange(S), policy]
    return np.linalg.solve(np.eye(S) - discount * Ppi, Rpi)


def expected_reward(P, R3):
    """pymdptoolbox's R (A, S, S) as R(s, a) = sum_s' P[a][s, s'] R[a][s, s']."""
    return (P * R3).sum(axis=2).T


def random_model(rng, S, A, successors=3):
    P = np.zeros((A, S, S))
    for a in range(A):
        for s in range(S):
            cols = rng.choice(S, size=min(successors, S), replace=False)
            w = rng.random(len(cols)) + 0.05
            P[a, s, cols] = w / w.sum()
    R = rng.random((S, A))
    return P, R
