"""Models from arrays: layouts, the joint action order, files, pickling, and bad input in the
loader's own words."""
import json
import pickle

import numpy as np
import pytest
from scipy import sparse

import apsolve
from reference import random_model


def test_dense_arrays_become_row_grouped_csr():
    rng = np.random.default_rng(1)
    P, R = random_model(rng, S=5, A=3)
    m = apsolve.model(P, R, 0.9)
    assert (m.num_states, m.num_actions, m.period) == (5, 3, 1)
    dense = np.zeros((5 * 3, 5))
    indptr, indices, data = m.indptr, m.indices, m.data
    for row in range(15):
        for j in range(indptr[row], indptr[row + 1]):
            dense[row, indices[j]] = data[j]
    for s in range(5):
        for a in range(3):
            np.testing.assert_array_equal(dense[s * 3 + a], P[a, s])
    np.testing.assert_array_equal(m.reward, R.reshape(-1))
    np.testing.assert_array_equal(m.initial, np.eye(5)[0])
    assert not m.data.flags.writeable


def test_sparse_list_and_reward_layouts_agree():
    rng = np.random.default_rng(2)
    P, R = random_model(rng, S=6, A=2)
    R3 = rng.random((2, 6, 6))
    expected = (P * R3).sum(axis=2).T  # (S, A)
    dense = apsolve.model(P, R3, 0.8)
    listed = apsolve.model([sparse.csr_matrix(P[a]) for a in range(2)],
                           [sparse.coo_matrix(R3[a]) for a in range(2)], 0.8)
    for m in (dense, listed):
        np.testing.assert_allclose(m.reward, expected.reshape(-1), rtol=1e-14)
        np.testing.assert_array_equal(m.data, dense.data)
        np.testing.assert_array_equal(m.indices, dense.indices)
    per_state = apsolve.model(P, R[:, 0], 0.8)
    np.testing.assert_array_equal(per_state.reward, np.repeat(R[:, 0], 2))


def test_factors_follow_fa_mdp_joint_action_order():
    rng = np.random.default_rng(3)
    P, R = random_model(rng, S=4, A=6)
    m = apsolve.model(P, R, 0.9, factors=[("x", 2, 2), ("y", ["lo", "mid", "hi"], 3)])
    assert m.persistence == [2, 3] and m.sizes == [2, 3] and m.period == 6
    # a = x * 3 + y: first factor most significant.
    assert [m.action_label(a) for a in range(6)] == [
        "(0,lo)", "(0,mid)", "(0,hi)", "(1,lo)", "(1,mid)", "(1,hi)"]
    single = apsolve.model(P, R, 0.9, persistence=4)
    assert single.factors == [("a", [str(i) for i in range(6)], 4)]


def test_from_csr_matches_dense_build():
    rng = np.random.default_rng(4)
    P, R = random_model(rng, S=7, A=4)
    m = apsolve.model(P, R, 0.95, factors=[("x", 2, 1), ("y", 2, 2)], initial=np.full(7, 1 / 7))
    again = apsolve.from_csr(m.indptr, m.indices.astype(np.int32), m.data, m.reward, 0.95,
                             factors=[("x", 2, 1), ("y", 2, 2)], initial=np.full(7, 1 / 7))
    for name in ("indptr", "indices", "data", "reward", "initial"):
        np.testing.assert_array_equal(getattr(again, name), getattr(m, name))


@pytest.mark.parametrize("ending", [".json", ".cbor", ".msgpack"])
def test_save_and_load_every_encoding(tmp_path, ending):
    rng = np.random.default_rng(5)
    P, R = random_model(rng, S=5, A=4)
    m = apsolve.model(P, R, 0.9, factors=[("x", 2, 2), ("y", 2, 3)], name="saved",
                      states=[f"s{i}" for i in range(5)], initial=np.full(5, 0.2))
    path = tmp_path / f"m{ending}"
    m.save(str(path))
    back = apsolve.load(path)
    assert back.name == "saved" and back.states == m.states and back.factors == m.factors
    for name in ("indptr", "indices", "data", "reward", "initial"):
        np.testing.assert_array_equal(getattr(back, name), getattr(m, name))
    a = apsolve.solve(m)
    b = apsolve.solve(back)
    assert a.objective == b.objective


def test_model_pickles():
    rng = np.random.default_rng(6)
    P, R = random_model(rng, S=4, A=2)
    m = apsolve.model(P, R, 0.7, persistence=2)
    back = pickle.loads(pickle.dumps(m))
    assert back.factors == m.factors and back.discount == m.discount
    np.testing.assert_array_equal(back.data, m.data)


def bad_forest():
    P = np.zeros((2, 4, 4))
    P[0, :, 0] = 0.1
    for s in range(4):
        P[0, s, min(s + 1, 3)] += 0.9
    P[1, :, 0] = 1.0
    return P, np.ones((4, 2))


@pytest.mark.parametrize("edit, message", [
    (lambda P, R: P.__setitem__((1, 2, 0), -0.25) or P.__setitem__((1, 2, 1), 1.25),
     "P[1][2, 0]: a probability must not be negative, got -0.25"),
    (lambda P, R: P.__setitem__((0, 3, 3), 0.8),
     "P[0][3, :]: the probabilities sum to 0.9 instead of 1 (tolerance 1e-9)"),
    (lambda P, R: P.__setitem__((1, 1, 2), np.nan),
     "P[1][1, 2]: a probability must be a finite number, got the number NaN"),
    (lambda P, R: R.__setitem__((2, 1), np.inf),
     "R[2, 1]: reward must be a finite number, got the number infinity"),
])
def test_bad_values_name_the_array_and_index(edit, message):
    P, R = bad_forest()
    edit(P, R)
    with pytest.raises(ValueError) as err:
        apsolve.model(P, R, 0.9)
    assert str(err.value) == message


def test_bad_header_values_use_the_loader_messages():
    P, R = bad_forest()
    with pytest.raises(ValueError,
                       match=r"^discount: discount must satisfy 0 <= discount < 1, got 1.5$"):
        apsolve.model(P, R, 1.5)
    with pytest.raises(ValueError, match=r"^factors\[1\]\.persistence: persistence must be an "
                                         r"integer from 1 to 1048576, got the integer 0$"):
        apsolve.model(np.stack([P[0], P[1], P[0], P[1]]), np.ones((4, 4)), 0.9,
                      factors=[("x", 2, 1), ("y", 2, 0)])
    with pytest.raises(ValueError, match=r"^factors\[0\]\.persistence: .*got the integer 0$"):
        apsolve.model(P, R, 0.9, persistence=0)
    with pytest.raises(ValueError, match=r"^factors\[0\]\.values: a factor needs at least one "
                                         r"value, got the integer 0$"):
        apsolve.from_csr([0, 1], [0], [1.0], [0.0], 0.9, factors=[("x", 0, 1)])
    with pytest.raises(ValueError, match=r"^factors\[1\]\.name: duplicate factor name \"x\""):
        apsolve.model(np.stack([P[0], P[1], P[0], P[1]]), np.ones((4, 4)), 0.9,
                      factors=[("x", 2, 1), ("x", 2, 1)])
    with pytest.raises(ValueError, match=r"^initial: the initial probabilities sum to 0.5 instead"):
        apsolve.model(P, R, 0.9, initial=[0.25, 0.25, 0, 0])
    with pytest.raises(ValueError, match=r"^initial\[2\]: a probability must not be negative"):
        apsolve.model(P, R, 0.9, initial=[1.0, 0.5, -0.5, 0])


def test_array_messages_are_the_loaders_own(tmp_path):
    """The same bad value in a JSON file and in an array: the problem text is identical."""
    doc = {"format": "fa-mdp/1", "discount": 0.9, "states": 2,
           "factors": [{"name": "a", "values": 2}],
           "transitions": [{"state": 1, "action": [1], "next": {"0": -0.25, "1": 1.25}},
                           {"state": "*", "action": "*", "next": {"0": 1.0}}]}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(apsolve.InputError) as from_file:
        apsolve.load(path)
    assert from_file.value.pointer == "/transitions/0/next/0"
    P = np.zeros((2, 2, 2))
    P[:, :, 0] = 1.0
    P[1, 1] = [-0.25, 1.25]
    with pytest.raises(ValueError) as from_arrays:
        apsolve.model(P, np.zeros((2, 2)), 0.9)
    assert str(from_arrays.value) == "P[1][1, 0]: " + from_file.value.problem
    doc["transitions"][0]["next"] = {"0": 0.5, "1": 0.4}
    path.write_text(json.dumps(doc))
    with pytest.raises(apsolve.InputError) as from_file:
        apsolve.load(path)
    P[1, 1] = [0.5, 0.4]
    with pytest.raises(ValueError) as from_arrays:
        apsolve.model(P, np.zeros((2, 2)), 0.9)
    assert str(from_arrays.value) == "P[1][1, :]: " + from_file.value.problem


def test_bad_shapes_and_dtypes():
    P, R = bad_forest()
    with pytest.raises(ValueError, match=r"^P has shape \(4, 4\); expected \(A, S, S\)$"):
        apsolve.model(P[0], R, 0.9)
    with pytest.raises(ValueError, match=r"^R has shape \(3, 2\); expected"):
        apsolve.model(P, R[:3], 0.9)
    with pytest.raises(ValueError, match=r"^P must hold real numbers, got dtype complex128$"):
        apsolve.model(P.astype(complex), R, 0.9)
    with pytest.raises(ValueError, match=r"^R must hold real numbers, got dtype <U1$"):
        apsolve.model(P, np.full((4, 2), "x"), 0.9)
    with pytest.raises(ValueError, match=r"^the factors give 4 joint actions but P has 2$"):
        apsolve.model(P, R, 0.9, factors=[("x", 2, 1), ("y", 2, 1)])
    with pytest.raises(ValueError, match=r"^P\[1\] has shape \(3, 3\)"):
        apsolve.model([sparse.csr_matrix(P[0]), sparse.csr_matrix(P[1][:3, :3])], R, 0.9)


def test_bad_csr():
    indptr = np.array([0, 1, 2, 3, 5])
    indices = np.array([0, 1, 1, 0, 0])
    data = np.array([1.0, 1.0, 1.0, 0.5, 0.5])
    reward = np.zeros(4)
    with pytest.raises(ValueError) as err:
        apsolve.from_csr(indptr, indices, data, reward, 0.9, factors=[("a", 2)])
    assert str(err.value) == ("data[4] (state 1, action 1): successor 0 appears twice in this row "
                              "(also entry 3)")
    indices[2] = 7
    with pytest.raises(ValueError) as err:
        apsolve.from_csr(indptr, indices, data, reward, 0.9, factors=[("a", 2)])
    assert str(err.value) == ("indices[2] (state 1, action 0): state index 7 is out of range: the "
                              "model has 2 states (indices 0 to 1)")
    with pytest.raises(ValueError, match=r"^indices must hold integers, got dtype float64$"):
        apsolve.from_csr(indptr, indices.astype(float), data, reward, 0.9, factors=[("a", 2)])
    with pytest.raises(ValueError, match=r"^indptr\[2\] = 0 must lie between"):
        apsolve.from_csr(np.array([0, 1, 0, 3, 5]), indices, data, reward, 0.9, factors=[("a", 2)])
