"""apsolve.from_gymnasium and apsolve.evaluate_stationary on tables in Gymnasium's toy_text
layout, P[s][a] = [(prob, next, reward, terminated), ...], written here (Gymnasium is not a
dependency): FrozenLake 4x4 (slippery), CliffWalking 4x12 and a Taxi-like table whose
terminating transitions enter a state with rows of its own. Checked against value iteration
and linear solves on the tables themselves, where a terminated transition ends the episode."""
import numpy as np
import pytest

import apsolve
from reference import executed_actions, persistent_optimum

LEFT, DOWN, RIGHT, UP = range(4)
MOVES = {LEFT: (0, -1), DOWN: (1, 0), RIGHT: (0, 1), UP: (-1, 0)}


def frozen_lake(desc=("SFFF", "FHFH", "FFFH", "HFFG"), slippery=True):
    rows, cols = len(desc), len(desc[0])
    P = {}
    for s in range(rows * cols):
        r, c = divmod(s, cols)
        P[s] = {}
        for a in range(4):
            if desc[r][c] in "GH":
                P[s][a] = [(1.0, s, 0.0, True)]
                continue
            dirs = [(a - 1) % 4, a, (a + 1) % 4] if slippery else [a]
            out = []
            for d in dirs:
                nr = min(max(r + MOVES[d][0], 0), rows - 1)
                nc = min(max(c + MOVES[d][1], 0), cols - 1)
                cell = desc[nr][nc]
                out.append((1.0 / len(dirs), nr * cols + nc, float(cell == "G"), cell in "GH"))
            P[s][a] = out
    return P


def cliff_walking(rows=4, cols=12):
    start, goal = (rows - 1) * cols, rows * cols - 1
    P = {}
    for s in range(rows * cols):
        r, c = divmod(s, cols)
        P[s] = {}
        for a, (dr, dc) in zip((UP, RIGHT, DOWN, LEFT), ((-1, 0), (0, 1), (1, 0), (0, -1))):
            nr, nc = min(max(r + dr, 0), rows - 1), min(max(c + dc, 0), cols - 1)
            n = nr * cols + nc
            if nr == rows - 1 and 0 < nc < cols - 1:
                P[s][a] = [(1.0, start, -100.0, False)]
            else:
                P[s][a] = [(1.0, n, -1.0, n == goal)]
    return P


def taxi_like():
    # 0 -> 1 -> 2 with a coin flip; "drop" (action 1) in state 2 ends the episode in state 3,
    # whose own rows (never played) move on to state 0.
    return {0: {0: [(1.0, 1, 0.0, False)], 1: [(0.5, 0, -1.0, False), (0.5, 2, -1.0, False)]},
            1: {0: [(1.0, 2, 0.0, False)], 1: [(1.0, 0, -1.0, False)]},
            2: {0: [(1.0, 2, -0.5, False)], 1: [(1.0, 3, 20.0, True)]},
            3: {0: [(1.0, 0, 0.0, False)], 1: [(1.0, 0, 0.0, False)]}}


TAXI_MAP = ["+---------+", "|R: | : :G|", "| : | : : |", "| : : : : |", "| | : | : |",
            "|Y| : |B: |", "+---------+"]
TAXI_LOCS = [(0, 0), (0, 4), (4, 0), (4, 3)]


def taxi():
    """Gymnasium's Taxi-v3 table as its documentation describes it: 500 states
    ((row * 5 + col) * 5 + passenger) * 4 + destination, passenger 4 = in the taxi; actions
    south, north, east, west, pickup, dropoff; -1 a step, -10 an illegal pickup or dropoff,
    +20 and the end of the episode for the dropoff at the destination."""
    P = {}
    for row in range(5):
        for col in range(5):
            for passenger in range(5):
                for dest in range(4):
                    s = ((row * 5 + col) * 5 + passenger) * 4 + dest
                    P[s] = {}
                    for a in range(6):
                        r2, c2, p2, reward, done = row, col, passenger, -1.0, False
                        if a == 0:
                            r2 = min(row + 1, 4)
                        elif a == 1:
                            r2 = max(row - 1, 0)
                        elif a == 2 and TAXI_MAP[1 + row][2 * col + 2] == ":":
                            c2 = col + 1
                        elif a == 3 and TAXI_MAP[1 + row][2 * col] == ":":
                            c2 = col - 1
                        elif a == 4:
                            if passenger < 4 and (row, col) == TAXI_LOCS[passenger]:
                                p2 = 4
                            else:
                                reward = -10.0
                        elif a == 5:
                            if (row, col) == TAXI_LOCS[dest] and passenger == 4:
                                p2, reward, done = dest, 20.0, True
                            elif (row, col) in TAXI_LOCS and passenger == 4:
                                p2 = TAXI_LOCS.index((row, col))
                            else:
                                reward = -10.0
                        n = ((r2 * 5 + c2) * 5 + p2) * 4 + dest
                        P[s][a] = [(1.0, n, reward, done)]
    return P


def taxi_initial():
    d = np.zeros(500)
    for s in range(500):
        passenger, dest = (s // 4) % 5, s % 4
        d[s] = passenger < 4 and passenger != dest
    return d / d.sum()


TABLES = {"frozen_lake": frozen_lake(), "frozen_lake_8x8_deterministic": frozen_lake(
    ("SFFFFFFF", "FFFFFFFF", "FFFHFFFF", "FFFFFHFF", "FFFHFFFF", "FHHFFFHF", "FHFFHFHF",
     "FFFHFFFG"), slippery=False), "cliff_walking": cliff_walking(), "taxi_like": taxi_like()}


def terminal_states(P):
    return sorted({n for s in P for a in P[s] for _, n, _, d in P[s][a] if d})


def table_value_iteration(P, gamma, tol=1e-13):
    """V* on the table itself: V(s) = max_a sum p (r + gamma (1 - done) V(next)), with
    V = 0 at terminal states (the episode is over there)."""
    S, A = len(P), len(P[0])
    e = np.array([(s * A + a, p, n, r, d) for s in P for a in P[s] for p, n, r, d in P[s][a]])
    row, prob, nxt, rew, done = e[:, 0].astype(int), e[:, 1], e[:, 2].astype(int), e[:, 3], e[:, 4]
    term = terminal_states(P)
    V = np.zeros(S)
    while True:
        Q = np.bincount(row, prob * (rew + gamma * (1 - done) * V[nxt]), S * A).reshape(S, A)
        Q[term] = 0.0
        new = Q.max(axis=1)
        if np.max(np.abs(new - V)) * gamma / (1 - gamma) < tol:
            return new
        V = new


def table_policy_value(P, gamma, pi):
    """V of a stochastic policy pi (S, A) on the table, by a dense linear solve."""
    S, A = len(P), len(P[0])
    term = set(terminal_states(P))
    M, b = np.eye(S), np.zeros(S)
    for s in range(S):
        if s in term:
            continue
        for a in range(A):
            for p, n, r, d in P[s][a]:
                b[s] += pi[s, a] * p * r
                if not d:
                    M[s, n] -= gamma * pi[s, a] * p
    return np.linalg.solve(M, b)


def dense(P):
    """(P (A, S, S), R (S, A)) of the absorbing construction, written here independently."""
    S, A = len(P), len(P[0])
    term = set(terminal_states(P))
    T, R = np.zeros((A, S, S)), np.zeros((S, A))
    for s in range(S):
        for a in range(A):
            if s in term:
                T[a, s, s] = 1.0
                continue
            for p, n, r, _ in P[s][a]:
                T[a, s, n] += p
                R[s, a] += p * r
    return T, R


@pytest.mark.parametrize("name", sorted(TABLES))
def test_optimum_matches_the_table(name):
    P = TABLES[name]
    m = apsolve.from_gymnasium(P, discount=0.95)
    assert m.num_states == len(P) and m.num_actions == len(P[0])
    assert m.labels == {"terminal": terminal_states(P)}
    r = apsolve.solve(m, tolerance=1e-11)
    v = table_value_iteration(P, 0.95)
    assert r.converged and np.max(np.abs(r.values - v)) <= 1e-10 * max(1, np.abs(v).max())
    assert np.all(np.abs(r.values[terminal_states(P)]) <= r.error_bound)


@pytest.mark.parametrize("name", ["frozen_lake", "taxi_like"])
def test_optimum_with_persistence(name):
    P = TABLES[name]
    T, R = dense(P)
    A = T.shape[0]
    for c in (2, 3):
        m = apsolve.from_gymnasium(P, discount=0.9, persistence=c)
        r = apsolve.solve(m, tolerance=1e-11)
        v = persistent_optimum(T, R, 0.9, [A], [c])
        assert np.max(np.abs(r.values - v)) <= 1e-10 * max(1, np.abs(v).max())


@pytest.mark.parametrize("name", sorted(TABLES))
def test_learned_policies_are_evaluated_exactly(name):
    P = TABLES[name]
    S, A = len(P), len(P[0])
    m = apsolve.from_gymnasium(P, discount=0.9)
    rng = np.random.default_rng(len(name))
    greedy = rng.integers(0, A, size=S)
    ev = apsolve.evaluate_stationary(m, greedy, tolerance=1e-12)
    exact = table_policy_value(P, 0.9, np.eye(A)[greedy])
    assert np.max(np.abs(ev.values - exact)) <= 1e-10 * max(1, np.abs(exact).max())
    pi = rng.random((S, A))
    pi /= pi.sum(axis=1, keepdims=True)
    ev = apsolve.evaluate_stationary(m, pi, tolerance=1e-12)
    exact = table_policy_value(P, 0.9, pi)
    assert np.max(np.abs(ev.values - exact)) <= 1e-10 * max(1, np.abs(exact).max())
    # The optimal policy's value is the optimum.
    best = apsolve.solve(m, tolerance=1e-11)
    ev = apsolve.evaluate_stationary(m, best.policy[0][:, 0].astype(np.int64), tolerance=1e-12)
    assert np.max(np.abs(ev.values - best.values)) <= 1e-9


def test_stationary_policy_under_persistence():
    # The proposal is taken only where the factor is free; the chain on (phase, state, held
    # action) is solved here by a dense linear solve.
    P = TABLES["frozen_lake"]
    T, R = dense(P)
    A, S, _ = T.shape
    c, gamma = 3, 0.9
    proposal = np.random.default_rng(0).integers(0, A, size=S)
    m = apsolve.from_gymnasium(P, discount=gamma, persistence=c)
    ev = apsolve.evaluate_stationary(m, proposal, tolerance=1e-12)
    exe = executed_actions([A], [c])
    n = c * S * A
    index = lambda t, s, prev: (t * S + s) * A + prev  # noqa: E731
    M, b = np.eye(n), np.zeros(n)
    for t in range(c):
        for s in range(S):
            for prev in range(A):
                a = exe[t, prev, proposal[s]]
                i = index(t, s, prev)
                b[i] = R[s, a]
                for s2 in np.flatnonzero(T[a, s]):
                    M[i, index((t + 1) % c, s2, a)] -= gamma * T[a, s, s2]
    V = np.linalg.solve(M, b)
    expected = V[[index(0, s, 0) for s in range(S)]]
    assert np.max(np.abs(ev.values - expected)) <= 1e-10


def test_an_environment_object_and_its_initial_distribution():
    class Unwrapped:
        P = TABLES["cliff_walking"]
        initial_state_distrib = np.eye(48)[36]

    class Env:
        unwrapped = Unwrapped()

    m = apsolve.from_gymnasium(Env(), discount=0.9)
    r = apsolve.solve(m, tolerance=1e-11)
    assert r.objective == pytest.approx(r.values[36], abs=1e-12)
    # The cliff walk's optimum from the start: 13 steps of -1 along the cliff edge.
    assert r.values[36] == pytest.approx(-sum(0.9 ** k for k in range(13)), abs=1e-9)


def test_bad_tables_are_refused():
    P = taxi_like()
    P[0][1] = [(0.5, 0, -1.0, False), (0.25, 2, -1.0, False)]
    with pytest.raises(ValueError, match=r"^P\[0\]\[1\]: the probabilities sum to 0.75"):
        apsolve.from_gymnasium(P)
    P = taxi_like()
    P[1][0] = [(1.0, 3, 0.0, False)]  # enters the terminal state without terminating
    with pytest.raises(ValueError, match="without terminating"):
        apsolve.from_gymnasium(P)
    # As in Taxi's table: a state no episode reaches may enter a terminal state freely.
    P = taxi_like()
    P[4] = {0: [(1.0, 3, 0.0, False)], 1: [(1.0, 4, 0.0, False)]}
    m = apsolve.from_gymnasium(P)
    assert m.num_states == 5
    with pytest.raises(ValueError, match=r"P\[4\]\[0\] enters state 3 without terminating"):
        apsolve.from_gymnasium(P, initial=[0.5, 0, 0, 0, 0.5])
    P = taxi_like()
    del P[2][1]
    with pytest.raises(ValueError, match=r"P\[2\] has 1 actions"):
        apsolve.from_gymnasium(P)
    with pytest.raises(ValueError, match=r"\(S,\) = \(4,\)"):
        apsolve.evaluate_stationary(apsolve.from_gymnasium(taxi_like()), np.zeros((3,), int)[None])


def test_labels_of_array_models():
    P, R = dense(taxi_like())
    m = apsolve.model(P, R, 0.9, labels={"goal": [3], "start": np.array([1, 0])})
    assert m.labels == {"goal": [3], "start": [0, 1]}
    with pytest.raises(ValueError, match="labels"):
        apsolve.model(P, R, 0.9, labels={"goal": [7]})


def test_taxi_from_its_environment():
    class Env:
        class unwrapped:  # noqa: N801 (Gymnasium's attribute)
            P = taxi()
            initial_state_distrib = taxi_initial()

    m = apsolve.from_gymnasium(Env(), discount=0.9)
    assert m.num_states == 500 and m.num_actions == 6
    term = terminal_states(Env.unwrapped.P)
    # The dropoff's states: taxi and passenger at the destination, one per destination.
    assert term == [((r * 5 + c) * 5 + d) * 4 + d for d, (r, c) in enumerate(TAXI_LOCS)]
    r = apsolve.solve(m, tolerance=1e-11)
    v = table_value_iteration(Env.unwrapped.P, 0.9)
    assert np.max(np.abs(r.values - v)) <= 1e-9
    assert r.objective == pytest.approx(taxi_initial() @ v, abs=1e-9)
    # The table alone starts in state 0, itself terminal (its passenger is at its destination).
    alone = apsolve.solve(apsolve.from_gymnasium(Env.unwrapped.P))
    assert abs(alone.objective) <= alone.error_bound
    slow = apsolve.solve(apsolve.from_gymnasium(Env(), discount=0.9, persistence=2),
                         tolerance=1e-11)
    assert slow.objective < r.objective  # holding each action two steps costs the taxi
