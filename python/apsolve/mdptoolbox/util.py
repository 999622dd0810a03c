"""pymdptoolbox's ``util`` module: checks that (P, R) describe an MDP.

``check(P, R)`` and ``checkSquareStochastic(matrix)`` raise the classes of
``mdptoolbox.error`` as pymdptoolbox does. A row is stochastic when it sums to one within
the library's tolerance (the one every model builder and file loader applies), where
pymdptoolbox uses 10 machine epsilons; a (P, R) that passes ``check`` is a model the
solver classes accept.
"""
import numpy as _np

from .. import _apsolve
from .._model import per_action
from . import error as _error

__all__ = ["check", "checkSquareStochastic", "getSpan", "isNonNegative", "isSquare",
           "isStochastic"]

_P_SHAPE = ("The transition probability array must have the shape (A, S, S) with S : number "
            "of states greater than 0 and A : number of actions greater than 0. i.e. "
            "P.shape = (A, S, S)")
_R_SHAPE = ("The reward matrix R must be an array of shape (A, S, S) or (S, A) with S : "
            "number of states greater than 0 and A : number of actions greater than 0. i.e. "
            "R.shape = (S, A) or (A, S, S).")
_OBJ_SQUARE = ("Each element of an object array for transition probabilities and rewards "
               "must contain an SxS ndarray or matrix; i.e. P[a].shape = (S, S) or "
               "R[a].shape = (S, S).")


def _is_sparse(x):
    return hasattr(x, "tocsr") and hasattr(x, "nnz")


def _shape(x):
    return x.shape if hasattr(x, "shape") else _np.shape(x)


def _list_dimensions(items):
    if len(items) == 0:
        return 0, 0, 0
    first = _shape(items[0])
    if len(first) != 2:
        raise _error.InvalidError(_OBJ_SQUARE)
    for m in items[1:]:
        if _shape(m) != first:
            raise _error.InvalidError(_OBJ_SQUARE)
    return (len(items),) + tuple(first)


def check(P, R):
    """Raises an ``mdptoolbox.error`` exception unless P and R define an MDP.

    P: (A, S, S) array, or A (S, S) matrices (numpy, numpy.matrix or scipy.sparse) in a list,
    tuple, dict or object array. R: (S, A), (S,), (A, S, S), or A per-action matrices.
    """
    items = per_action(P)
    if items is not None:
        aP, sP0, sP1 = _list_dimensions(items)
    elif getattr(P, "ndim", None) == 3:
        aP, sP0, sP1 = P.shape
        items = [P[a] for a in range(aP)]
    else:
        raise _error.InvalidError(_P_SHAPE)
    if aP <= 0:
        raise _error.InvalidError("The number of actions in P must be greater than 0.")
    if sP0 <= 0:
        raise _error.InvalidError("The number of states in P must be greater than 0.")
    rewards = per_action(R)
    if rewards is not None and len(rewards) == aP and len(_shape(rewards[0])) > 0:
        aR, sR0, sR1 = _reward_list_dimensions(rewards, sP0)
    else:
        shape = _shape(R) if rewards is None else (len(rewards),)
        if len(shape) == 1 and shape[0] == sP0:
            aR, sR0, sR1 = aP, sP0, sP0
        elif len(shape) == 2:
            (sR0, aR), sR1 = shape, shape[0]
        elif len(shape) == 3:
            aR, sR0, sR1 = shape
        else:
            raise _error.InvalidError(_R_SHAPE)
    for bad, msg in ((sR0 <= 0, "The number of states in R must be greater than 0."),
                     (aR <= 0, "The number of actions in R must be greater than 0."),
                     (sR0 != sR1, "The matrix R must be square with respect to states."),
                     (sP0 != sR0, "The number of states must agree in P and R."),
                     (aP != aR, "The number of actions must agree in P and R.")):
        if bad:
            raise _error.InvalidError(msg)
    for m in items:
        checkSquareStochastic(m)


def _reward_list_dimensions(rewards, S):
    """Per-action rewards: (S, S) per successor, or a vector (S,), (1, S), (S, 1)."""
    shapes = {_shape(r) for r in rewards}
    if len(shapes) != 1:
        raise _error.InvalidError(_OBJ_SQUARE)
    shape = shapes.pop()
    if shape in ((S,), (1, S), (S, 1)):
        return len(rewards), S, S
    if len(shape) != 2:
        raise _error.InvalidError(_R_SHAPE)
    return (len(rewards),) + tuple(shape)


def isSquare(matrix):
    """True when ``matrix`` is two-dimensional and square."""
    shape = _shape(matrix)
    return len(shape) == 2 and shape[0] == shape[1]


def isStochastic(matrix):
    """True when every row sums to one within the library's tolerance."""
    sums = _np.asarray(matrix.sum(axis=1) if _is_sparse(matrix)
                       else _np.asarray(matrix, dtype=float).sum(axis=1), dtype=float).ravel()
    return bool(_np.all(_np.abs(sums - 1.0) <= _apsolve.probability_sum_tolerance))


def isNonNegative(matrix):
    """True when no entry is negative (nor NaN)."""
    values = matrix.data if _is_sparse(matrix) else _np.asarray(matrix, dtype=float)
    return bool(_np.all(values >= 0))


def checkSquareStochastic(matrix):
    """Raises SquareError, StochasticError or NonNegativeError (in that order of checks)
    unless ``matrix`` is a square row-stochastic matrix with non-negative entries."""
    if not isSquare(matrix):
        raise _error.SquareError
    if not isStochastic(matrix):
        raise _error.StochasticError
    if not isNonNegative(matrix):
        raise _error.NonNegativeError


def getSpan(array):
    """max(array) - min(array)."""
    return array.max() - array.min()
