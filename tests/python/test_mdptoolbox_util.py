"""mdptoolbox.util and mdptoolbox.error, and the containers and reward layouts pymdptoolbox
accepts: each gives the model that the plain (A, S, S) / (S, A) arrays give."""
import numpy as np
import pytest
from scipy import sparse

import apsolve
from apsolve import mdptoolbox
from apsolve.mdptoolbox import error, util

pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")  # np.matrix


def stochastic(rng, A, S):
    P = rng.random((A, S, S)) * (rng.random((A, S, S)) < 0.6) + np.eye(S)[None] * 0.01
    return P / P.sum(axis=2, keepdims=True)


def containers(P):
    """The same transitions in every container pymdptoolbox's check takes."""
    A = len(P)
    obj = np.empty(A, dtype=object)
    for a in range(A):
        obj[a] = sparse.csr_matrix(P[a])
    dense_obj = np.empty(A, dtype=object)
    for a in range(A):
        dense_obj[a] = np.matrix(P[a])
    return {"array": P, "list": [P[a] for a in range(A)], "tuple": tuple(P),
            "dict": {a: P[a] for a in range(A)}, "object-sparse": obj,
            "object-matrix": dense_obj, "list-sparse": [sparse.coo_matrix(p) for p in P]}


@pytest.mark.parametrize("kind", ["array", "list", "tuple", "dict", "object-sparse",
                                  "object-matrix", "list-sparse"])
def test_every_container_passes_check_and_builds_the_same_model(kind):
    rng = np.random.default_rng(1)
    P = stochastic(rng, 3, 5)
    R = rng.standard_normal((5, 3))
    Pk = containers(P)[kind]
    assert util.check(Pk, R) is None
    ref = apsolve.model(P, R, 0.9)
    m = apsolve.model(Pk, R, 0.9)
    for field in ("indptr", "indices", "data", "reward"):
        np.testing.assert_array_equal(getattr(m, field), getattr(ref, field))
    pi = mdptoolbox.mdp.PolicyIteration(Pk, R, 0.9)
    pi.run()
    assert len(pi.P) == 3 and pi.S == 5 and pi.A == 3


def test_reward_layouts_are_expected_rewards():
    rng = np.random.default_rng(2)
    A, S = 2, 4
    P = stochastic(rng, A, S)
    R3 = rng.standard_normal((A, S, S))
    arrival = rng.standard_normal((A, S))  # reward on reaching s'
    state = rng.standard_normal(S)
    per_succ = np.einsum("ast,ast->sa", P, R3)
    cases = {
        "(A,S,S)": (R3, per_succ),
        "object sparse (S,S)": (np.array([sparse.csr_matrix(r) for r in R3] + [None])[:A],
                                per_succ),
        "list (S,) per successor state": ([arrival[a] for a in range(A)],
                                          np.einsum("ast,at->sa", P, arrival)),
        "list (1,S)": ([arrival[a][None, :] for a in range(A)],
                       np.einsum("ast,at->sa", P, arrival)),
        "list (S,1) per state": ([state[:, None] + a for a in range(A)],
                                 np.stack([state + a for a in range(A)], axis=1)),
        "(S,)": (state, np.repeat(state[:, None], A, axis=1)),
        "sparse (S,A)": (sparse.csr_matrix(per_succ), per_succ),
    }
    for name, (R, expected) in cases.items():
        assert util.check(P, R) is None, name
        m = apsolve.model(P, R, 0.5)
        np.testing.assert_allclose(np.asarray(m.reward).reshape(S, A), expected, rtol=0,
                                   atol=1e-14, err_msg=name)
        mdp = mdptoolbox.mdp.ValueIteration(P, R, 0.5)
        np.testing.assert_allclose(np.stack(mdp.R, axis=1), expected, rtol=0, atol=1e-14)


def test_check_raises_pymdptoolbox_exceptions():
    rng = np.random.default_rng(3)
    P = stochastic(rng, 2, 4)
    R = rng.random((4, 2))
    with pytest.raises(error.StochasticError):
        util.check(rng.random((2, 4, 4)) + 0.1, R)
    negative = P.copy()
    negative[1, 2, :] = [1.5, -0.5, 0, 0]
    with pytest.raises(error.NonNegativeError):
        util.check(negative, R)
    with pytest.raises(error.SquareError):
        util.checkSquareStochastic(np.full((3, 4), 0.25))
    with pytest.raises(error.InvalidError, match="agree in P and R"):
        util.check(P, rng.random((5, 2)))
    with pytest.raises(error.InvalidError, match="actions must agree"):
        util.check(P, rng.random((4, 3)))
    with pytest.raises(error.InvalidError):
        util.check(P[0], R)  # two-dimensional P
    with pytest.raises(error.InvalidError):
        util.check([P[0], np.eye(3)], R)  # per-action matrices of different shapes
    with pytest.raises(error.InvalidError, match="square with respect to states"):
        util.check(P, rng.random((2, 4, 3)))
    try:
        util.check(rng.random((2, 4, 4)) + 0.1, R)
    except error.Error as e:
        assert str(e).startswith("'PyMDPToolbox - ")
        assert isinstance(e, ValueError)
    assert util.checkSquareStochastic(sparse.eye(4).tocsr()) is None
    assert util.checkSquareStochastic(np.matrix(np.eye(4))) is None
    assert util.getSpan(np.array([3.0, -1.0, 2.0])) == 4.0


def test_row_sums_use_the_library_tolerance():
    P = np.array([[[0.5, 0.5], [1.0, 0.0]]])
    R = np.zeros((2, 1))
    for off, ok in ((0.5e-9, True), (2e-9, False)):
        Q = P.copy()
        Q[0, 0, 0] += off
        assert util.isStochastic(Q[0]) is ok
        if ok:
            apsolve.model(Q, R, 0.5)
        else:
            with pytest.raises(ValueError, match="sum"):
                apsolve.model(Q, R, 0.5)


def test_solvers_check_by_default_and_name_the_index_with_skip_check():
    P, R = mdptoolbox.example.forest()
    P[0, 1, 2] = 0.5
    with pytest.raises(error.StochasticError):
        mdptoolbox.mdp.ValueIteration(P, R, 0.9)
    with pytest.raises(ValueError, match=r"^P\[0\]\[1, :\]: the probabilities sum to 0.6"):
        mdptoolbox.mdp.ValueIteration(P, R, 0.9, skip_check=True)


@pytest.mark.parametrize("is_sparse", [False, True])
def test_rand_honours_the_mask(is_sparse):
    S, A = 6, 3
    mask2 = np.eye(S) + np.roll(np.eye(S), 1, axis=1)
    mask3 = np.stack([np.eye(S), np.ones((S, S)), mask2])
    for mask in (mask2, mask3):
        np.random.seed(4)
        P, R = mdptoolbox.example.rand(S, A, is_sparse=is_sparse, mask=mask)
        assert util.check(P, R) is None
        for a in range(A):
            Pa = P[a].toarray() if is_sparse else P[a]
            Ra = R[a].toarray() if is_sparse else R[a]
            allowed = (mask[a] if mask.ndim == 3 else mask) > 0
            assert np.all(Pa[~allowed] == 0) and np.all(Ra[~allowed] == 0)
            assert np.all(Pa[allowed] > 0)
            np.testing.assert_allclose(Pa.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="mask"):
        mdptoolbox.example.rand(S, A, mask=np.ones((S, S + 1)))


def test_rand_draws_as_pymdptoolbox_documents():
    # pymdptoolbox's docstring of rand: numpy.random.seed(0), rand(4, 3), first rows.
    np.random.seed(0)
    P, R = mdptoolbox.example.rand(4, 3)
    np.testing.assert_allclose(P[0, 0], [0.21977283, 0.14889403, 0.30343592, 0.32789723], atol=5e-9)
    np.testing.assert_allclose(P[0, 1], [1, 0, 0, 0], atol=0)
    np.testing.assert_allclose(P[2, 3], [0, 0, 1, 0], atol=0)
    np.testing.assert_allclose(R[0, 0], [-0.23311696, 0.58345008, 0.05778984, 0.13608912], atol=5e-9)
    np.testing.assert_allclose(R[2, 3], [0, 0, 0.55810204, 0], atol=5e-9)
    # Sparse: rand(100, 5, is_sparse=True) after seed 0 has 3296 entries in P[0] and R[0].
    np.random.seed(0)
    Ps, Rs = mdptoolbox.example.rand(100, 5, is_sparse=True)
    assert Ps[0].nnz == Rs[0].nnz == 3296 and all(p.nnz == r.nnz for p, r in zip(Ps, Rs))
    assert util.check(Ps, Rs) is None
    # The same seed, the same problem; the next draw another.
    np.random.seed(0)
    again, _ = mdptoolbox.example.rand(4, 3)
    assert np.array_equal(again, P)
    assert not np.array_equal(mdptoolbox.example.rand(4, 3)[0], P)


def test_example_arguments_raise_what_pymdptoolbox_raises():
    for call in (lambda: mdptoolbox.example.forest(S=1), lambda: mdptoolbox.example.forest(r1=0),
                 lambda: mdptoolbox.example.forest(p=1.5), lambda: mdptoolbox.example.rand(0, 2),
                 lambda: mdptoolbox.example.rand(3, 2, mask=np.ones((3, 6, 9)))):
        with pytest.raises(AssertionError):
            call()
        with pytest.raises(ValueError):
            call()
    with pytest.raises(TypeError):
        mdptoolbox.example.rand(3, 2, mask=True)
    mask = np.array([[1, 0, 0], [0, 1, 1], [1, 0, 1]])
    import scipy.sparse
    for m in (mask, scipy.sparse.csr_matrix(mask), np.zeros((3, 3))):
        for is_sparse in (False, True):
            P, R = mdptoolbox.example.rand(3, 2, is_sparse=is_sparse, mask=m)
            assert util.check(P, R) is None
    assert np.array_equal(mask, [[1, 0, 0], [0, 1, 1], [1, 0, 1]])  # the caller's mask is kept
