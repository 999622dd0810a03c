"""pymdptoolbox's example problems, written from its documented definitions."""
import numpy as np


def forest(S=3, r1=4, r2=2, p=0.1, is_sparse=False):
    """The forest-management problem: P (2, S, S) and R (S, 2).

    State s is the age class of the forest (0 youngest, S-1 oldest). Action 0 waits: the forest
    grows one class (the oldest stays) with probability 1-p, or a fire sends it to state 0 with
    probability p. Action 1 cuts: back to state 0. Rewards: waiting in the oldest state r1,
    cutting the oldest r2, cutting any other state but the youngest 1, everything else 0.
    """
    if S <= 1:
        raise ValueError("the number of states S must be greater than 1")
    if r1 <= 0 or r2 <= 0:
        raise ValueError("the rewards r1 and r2 must be positive")
    if not 0 <= p <= 1:
        raise ValueError("the fire probability p must be in [0, 1]")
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

    Each P[a] has a random pattern of successors (mask, (S, S) or (A, S, S), when given), at
    least one per row, with uniform random weights normalised to 1; R[a] holds uniform rewards
    in [-1, 1) on the same pattern. Draws come from numpy.random (seed it with
    numpy.random.seed for a reproducible problem). is_sparse: lists of scipy.sparse matrices.
    """
    if S < 1 or A < 1:
        raise ValueError("S and A must be positive")
    if mask is not None:
        mask = np.asarray(mask)
        if mask.shape not in ((S, S), (A, S, S)):
            raise ValueError(f"mask has shape {mask.shape}; expected (S, S) or (A, S, S)")
    P = np.zeros((A, S, S))
    R = np.zeros((A, S, S))
    for a in range(A):
        if mask is None:
            m = (np.random.random((S, S)) > np.random.random()).astype(float)
        else:
            m = (mask[a] if mask.ndim == 3 else mask).astype(float)
        for s in np.flatnonzero(m.sum(axis=1) == 0):
            m[s, np.random.randint(S)] = 1.0
        weights = m * np.random.random((S, S))
        for s in np.flatnonzero(weights.sum(axis=1) == 0):  # random() returned exactly 0
            weights[s, np.flatnonzero(m[s])[0]] = 1.0
        P[a] = weights / weights.sum(axis=1, keepdims=True)
        R[a] = m * (2 * np.random.random((S, S)) - 1)
    if is_sparse:
        from scipy import sparse
        return ([sparse.csr_matrix(P[a]) for a in range(A)],
                [sparse.csr_matrix(R[a]) for a in range(A)])
    return P, R
