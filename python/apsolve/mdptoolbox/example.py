"""pymdptoolbox's example problems, written from its documented definitions."""
import numpy as np


class ArgumentError(ValueError, AssertionError):
    """A bad argument of an example: a ValueError, and an AssertionError as pymdptoolbox's
    asserts raise, so either except clause catches it."""


def forest(S=3, r1=4, r2=2, p=0.1, is_sparse=False):
    """The forest-management problem: P (2, S, S) and R (S, 2).

    State s is the age class of the forest (0 youngest, S-1 oldest). Action 0 waits: the forest
    grows one class (the oldest stays) with probability 1-p, or a fire sends it to state 0 with
    probability p. Action 1 cuts: back to state 0. Rewards: waiting in the oldest state r1,
    cutting the oldest r2, cutting any other state but the youngest 1, everything else 0.
    """
    if S <= 1:
        raise ArgumentError("the number of states S must be greater than 1")
    if r1 <= 0 or r2 <= 0:
        raise ArgumentError("the rewards r1 and r2 must be positive")
    if not 0 <= p <= 1:
        raise ArgumentError("the fire probability p must be in [0, 1]")
    P = np.zeros((2, S, S))
    P[0, :, 0] = p
    P[0, np.arange(S - 1), np.arange(1, S)] = 1 - p
    P[0, S - 1, S - 1] = 1 - p
    P[1, :, 0] = 1.0
    R = np.zeros((S, 2))
    R[S - 1, 0] = r1
    R[1:, 1] = 1.0
    R[S - 1, 1] = r2
    if is_sparse:
        from scipy import sparse
        return [sparse.csr_matrix(P[0]), sparse.csr_matrix(P[1])], R
    return P, R


def small():
    """pymdptoolbox's very small MDP: two states, two actions, P (2, 2, 2) and R (2, 2).

    P[0] = [[0.5, 0.5], [0.8, 0.2]], P[1] = [[0, 1], [0.1, 0.9]]; R = [[5, 10], [-1, 2]]
    (R[s, a]).
    """
    P = np.array([[[0.5, 0.5], [0.8, 0.2]], [[0.0, 1.0], [0.1, 0.9]]])
    R = np.array([[5, 10], [-1, 2]])
    return P, R


def rand(S, A, is_sparse=False, mask=None):
    """A random MDP: P (A, S, S) and R (A, S, S), reward per (s, a, s').

    pymdptoolbox's random process, draw for draw, so numpy.random.seed(k) gives its problems:
    for each action a, each state s, in order: the row's successor pattern (mask[a][s] or
    mask[s] when a mask, (S, S) or (A, S, S), is given; else S uniforms kept above a threshold,
    a fresh uniform per row when dense, 2/3 when sparse), one random successor added to an
    empty pattern, uniform weights on the pattern normalised to 1 (dense: S draws, sparse: one
    per successor), then uniform rewards in [-1, 1) on it (as many draws). is_sparse: P and R
    as lists of scipy.sparse CSR matrices.
    """
    if S < 1 or A < 1:
        raise ArgumentError("S and A must be positive")
    if mask is not None:
        if hasattr(mask, "toarray"):
            mask = mask.toarray()
        if np.ndim(mask) == 0:
            raise TypeError("'mask' must be an (S, S) or (A, S, S) array of 0 and 1")
        mask = np.asarray(mask, dtype=float)
        if mask.shape not in ((S, S), (A, S, S)):
            raise ArgumentError(f"mask has shape {mask.shape}; expected (S, S) or (A, S, S)")
    P = np.zeros((A, S, S))
    R = np.zeros((A, S, S))
    for a in range(A):
        for s in range(S):
            if mask is None:
                u = np.random.random(S)
                m = (u > (2 / 3 if is_sparse else np.random.random())).astype(float)
            else:
                m = (mask[a, s] if mask.ndim == 3 else mask[s]).copy()
            if m.sum() == 0:
                m[np.random.randint(0, S)] = 1.0
            on = np.flatnonzero(m)
            if is_sparse:
                weights, rewards = np.zeros(S), np.zeros(S)
                weights[on] = np.random.random(len(on))
                rewards[on] = 2 * np.random.random(len(on)) - 1
            else:
                weights = m * np.random.random(S)
                rewards = m * (2 * np.random.random(S) - 1)
            if weights.sum() == 0:  # every draw exactly 0: keep the row stochastic
                weights[on[0]] = 1.0
            P[a, s] = weights / weights.sum()
            R[a, s] = rewards
    if is_sparse:
        from scipy import sparse
        return ([sparse.csr_matrix(P[a]) for a in range(A)],
                [sparse.csr_matrix(R[a]) for a in range(A)])
    return P, R
