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


def persistent_optimum(P, R, discount, sizes, persistence, tol=1e-13, available=None):
    """P (A, S, S), R (S, A): the optimal values V*(s) at phase 0. available (S, A) booleans:
    the contract's "next": null, where an (s, prev) with no available proposal that keeps the
    held values takes the max over every available action of s (the hold released)."""
    A, S, _ = P.shape
    exe = executed_actions(sizes, persistence)
    L = exe.shape[0]
    V = np.zeros((L, S, A))  # V[t][s, prev]
    while True:
        old = V.copy()
        for t in reversed(range(L)):
            nxt = V[(t + 1) % L]  # (S', executed action)
            q = R + discount * np.einsum("bsu,ub->sb", P, nxt)  # q[s, executed b]
            if available is None:
                V[t] = np.max(q[:, exe[t]], axis=2)  # over proposals, for each prev
            else:
                q = np.where(available, q, -np.inf)
                held = np.max(q[:, exe[t]], axis=2)
                V[t] = np.where(np.isneginf(held), np.max(q, axis=1, keepdims=True), held)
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


def finite_horizon(P, R, discount, N, sizes, persistence, h=None):
    """Backward induction on (state, previous joint action): V[n] (S, A) for n = 0..N, where
    V[n][s, prev] is the best value of the remaining N - n steps at phase n mod L."""
    A, S, _ = P.shape
    exe = executed_actions(sizes, persistence)
    L = exe.shape[0]
    V = [None] * (N + 1)
    V[N] = np.zeros((S, A)) + (0.0 if h is None else np.asarray(h, dtype=float)[:, None])
    for n in reversed(range(N)):
        q = R + discount * np.einsum("bsu,ub->sb", P, V[n + 1])
        V[n] = np.max(q[:, exe[n % L]], axis=2)
    return V


def stationary_gain(P, R, policy):
    """Average reward of a stationary policy on a unichain model: pi P_pi = pi, g = pi R_pi."""
    S = P.shape[1]
    Ppi = P[policy, np.arange(S), :]
    Rpi = R[np.arange(S), policy]
    M = np.vstack([Ppi.T - np.eye(S), np.ones(S)])
    pi = np.linalg.lstsq(M, np.r_[np.zeros(S), 1.0], rcond=None)[0]
    return float(pi @ Rpi)


def stationary_relative_values(P, R, policy):
    """pymdptoolbox's relative values of a stationary policy on a unichain model: g and h with
    h + g = R_pi + P_pi h and h[S-1] = g (its normalisation), one dense solve."""
    S = P.shape[1]
    Ppi = P[policy, np.arange(S), :]
    Rpi = R[np.arange(S), policy]
    return chain_relative_values(Ppi, Rpi, S - 1)


def chain_relative_values(Pc, Rc, ref):
    """(g, h) of a unichain chain: h + g = Rc + Pc h with h[ref] = g."""
    N = len(Rc)
    M = np.zeros((N + 1, N + 1))
    M[:N, :N] = np.eye(N) - Pc
    M[:N, N] = 1.0
    M[N, ref], M[N, N] = 1.0, -1.0
    x = np.linalg.solve(M, np.r_[Rc, 0.0])
    return float(x[N]), x[:N]


def persistent_relative_values(P, R, c, policy):
    """One factor held for c steps: the chain of the phase-0 decisions `policy` over (phase 0,
    state) and (phase t > 0, state, held action); its (g, h at phase 0), h[S-1] = g."""
    A, S, _ = P.shape
    N = S + (c - 1) * S * A
    node = lambda t, s, a: s if t == 0 else S + ((t - 1) * S + s) * A + a  # noqa: E731
    Pc, Rc = np.zeros((N, N)), np.zeros(N)
    for t in range(c):
        for s in range(S):
            for a in ([policy[s]] if t == 0 else range(A)):
                v = node(t, s, a)
                Rc[v] = R[s, a]
                for s2 in range(S):
                    Pc[v, node((t + 1) % c, s2, a)] += P[a, s, s2]
    g, h = chain_relative_values(Pc, Rc, S - 1)
    return g, h[:S]


def persistent_gain(P, R, sizes, persistence, tol=1e-12, max_cycles=200000):
    """Optimal average reward per step under persistence: relative value iteration on
    (phase, state, previous action) with the aperiodicity transform (half a self-loop per
    cycle), written without the library; exact to within tol."""
    A, S, _ = P.shape
    exe = executed_actions(sizes, persistence)
    L = exe.shape[0]
    U = np.zeros(S)
    for _ in range(max_cycles):
        W = np.repeat(U[:, None], A, axis=1)
        for t in reversed(range(L)):
            q = R + np.einsum("bsu,ub->sb", P, W)
            W = np.max(q[:, exe[t]], axis=2)
        W = 0.5 * W[:, 0] + 0.5 * U  # T_tau = tau T + (1 - tau) I, gain scaled by tau
        d = W - U
        if d.max() - d.min() < tol:
            return float((d.max() + d.min()) / (2 * 0.5 * L))
        U = W - W[0]
    raise AssertionError("reference relative value iteration did not converge")
