"""Gymnasium's tabular models (FrozenLake, Taxi, CliffWalking, any toy_text-style table) as
apsolve models, and the exact value of a policy learned on them.

The table is ``P[s][a] = [(prob, next, reward, terminated), ...]`` (``env.unwrapped.P``).
An episode ends on a transition with ``terminated`` True: its reward counts, nothing after
it. So every state that such a transition enters is made absorbing with reward 0 (its own
rows of the table, which Gymnasium never plays, are replaced) and labelled "terminal".
Gymnasium itself is not needed: any object with that table will do.
"""
import numpy as np

from . import _model, _solve


def _table(env_or_P):
    for obj in (env_or_P, getattr(env_or_P, "unwrapped", None)):
        if obj is not None and hasattr(obj, "P"):
            return obj.P, obj
    return env_or_P, None


def _entries(P, s, a):
    try:
        row = P[s][a]
    except (KeyError, IndexError, TypeError):
        raise ValueError(f"P[{s}][{a}] is missing: a table needs every action in every state")
    out = []
    for i, entry in enumerate(row):
        if len(entry) < 4:
            raise ValueError(f"P[{s}][{a}][{i}] = {entry!r}: expected (prob, next, reward, "
                             "terminated)")
        out.append((float(entry[0]), int(entry[1]), float(entry[2]), bool(entry[3])))
    if not out:
        raise ValueError(f"P[{s}][{a}] lists no transition")
    return out


def _check_terminal_entries(rows, is_terminal, start):
    """Refuses a table in which an episode can enter a terminal state without terminating
    (making that state absorbing would change the episode). Only states an episode reaches
    from the initial states count: Taxi's table has such rows in states no episode visits."""
    S = len(rows)
    seen = np.zeros(S, dtype=bool)
    stack = [int(s) for s in start if 0 <= s < S]
    seen[stack] = True
    while stack:
        s = stack.pop()
        if is_terminal[s]:
            continue
        for a, row in enumerate(rows[s]):
            for _, nxt, _, done in row:
                if not 0 <= nxt < S:
                    continue  # the library reports the index
                if is_terminal[nxt] and not done:
                    raise ValueError(
                        f"P[{s}][{a}] enters state {nxt} without terminating, but other "
                        "transitions end the episode there: a state cannot be both")
                if not done and not seen[nxt]:
                    seen[nxt] = True
                    stack.append(nxt)


def from_gymnasium(env_or_P, discount=0.99, persistence=None, factors=None, initial=None,
                   name="gymnasium"):
    """A model from a Gymnasium environment (its ``unwrapped.P``) or from the table itself.

    States 0..S-1 and actions 0..A-1 as the table numbers them; the expected reward of (s, a)
    is sum prob * reward over its entries (entries with the same next state merge). Terminal
    states (entered by a ``terminated`` transition) are absorbing with reward 0 and labelled
    "terminal"; a table in which an episode (from the initial states) can enter a terminal
    state without terminating is refused. initial: (S,) probabilities; default the environment's
    ``initial_state_distrib`` when it has one, else state 0. discount: 0.99, a common
    choice for these environments; give the one the agent is trained with. persistence and
    factors as for apsolve.model. Probabilities and rewards are checked by the library.
    """
    P, env = _table(env_or_P)
    S = len(P)
    if S == 0:
        raise ValueError("the table lists no state")
    A = len(P[0])
    for s in range(S):
        if len(P[s]) != A:
            raise ValueError(f"P[{s}] has {len(P[s])} actions but P[0] has {A}")
    rows = [[_entries(P, s, a) for a in range(A)] for s in range(S)]
    terminal = sorted({nxt for state in rows for row in state for _, nxt, _, done in row
                       if done and 0 <= nxt < S})
    is_terminal = np.zeros(S, dtype=bool)
    is_terminal[terminal] = True
    if initial is None and env is not None and hasattr(env, "initial_state_distrib"):
        initial = env.initial_state_distrib
    start = [0] if initial is None else np.flatnonzero(np.asarray(initial, dtype=float) > 0)
    _check_terminal_entries(rows, is_terminal, start)
    indptr, indices, data, reward = [0], [], [], []
    for s in range(S):
        for a in range(A):
            if is_terminal[s]:
                successors, r = {s: 1.0}, 0.0
            else:
                successors, r = {}, 0.0
                for prob, nxt, rew, _ in rows[s][a]:
                    successors[nxt] = successors.get(nxt, 0.0) + prob
                    r += prob * rew
            for nxt in sorted(successors):
                indices.append(nxt)
                data.append(successors[nxt])
            indptr.append(len(indices))
            reward.append(r)
    if initial is not None:
        initial = np.asarray(initial, dtype=float)
    factor_list = factors if factors is not None else [
        ("a", A, 1 if persistence is None else persistence)]
    if factors is not None and persistence is not None:
        raise ValueError("give persistence inside factors=[(name, values, persistence), ...] "
                         "or as persistence= for a single factor, not both")

    def where(kind, row, entry, column):
        s, a = divmod(row, A)
        return f"P[{s}][{a}]" + ("" if kind in ("sum", "reward") else f" (next state {column})")

    return _model.from_csr(np.array(indptr), np.array(indices), np.array(data),
                           np.array(reward), discount, factor_list, initial=initial, name=name,
                           where=where, labels={"terminal": terminal})


def evaluate_stationary(model, policy, **options):
    """The exact value of a stationary policy learned elsewhere (apsolve.Evaluation).

    policy: (S,) one action per state, or (S, A) action probabilities per state (rows summing
    to 1; for a Q-table pass Q.argmax(axis=1)). The policy proposes its action at every step;
    under persistence the held factors are kept (Eq. 4). Deterministic policies go to the
    library's evaluation as they are; a stochastic one (without persistence) is evaluated
    as its Markov chain, sum_a pi(a|s) P(s'|s, a), by the same evaluation. options: those of
    apsolve.evaluate.
    """
    p = np.asarray(policy)
    S, A = model.num_states, model.num_actions
    if p.ndim == 1:
        if p.dtype.kind not in "iu":
            raise ValueError(f"an (S,) policy holds integer actions, got dtype {p.dtype}")
        return _solve.evaluate(model, model.stationary_policy(p), **options)
    if p.shape != (S, A):
        raise ValueError(f"policy has shape {p.shape}; expected (S,) = ({S},) actions or "
                         f"(S, A) = ({S}, {A}) probabilities")
    p = p.astype(float)
    if np.any(~np.isfinite(p)) or np.any(p < 0) or np.any(np.abs(p.sum(axis=1) - 1) > 1e-9):
        raise ValueError("an (S, A) policy holds probabilities: non-negative rows summing to 1")
    if model.period > 1:
        raise ValueError("a stochastic policy under persistence is not supported; give one "
                         "action per state")
    chain = _chain(model, p)
    return _solve.evaluate(chain, [np.zeros((S, 1), dtype=np.int64)], **options)


def _chain(model, p):
    """The one-action model whose row s is sum_a p[s, a] (row s*A + a of the model)."""
    S, A = model.num_states, model.num_actions
    indptr = np.asarray(model.indptr, dtype=np.int64)
    rows = np.repeat(np.arange(S * A), np.diff(indptr))
    weights = p.reshape(S * A)[rows] * np.asarray(model.data)
    keep = weights > 0
    key = (rows[keep] // A) * S + np.asarray(model.indices, dtype=np.int64)[keep]
    cells, where = np.unique(key, return_inverse=True)  # sorted: by state, then successor
    probs = np.bincount(where, weights=weights[keep])
    ip = np.zeros(S + 1, dtype=np.int64)
    np.cumsum(np.bincount(cells // S, minlength=S), out=ip[1:])
    reward = (p * np.asarray(model.reward).reshape(S, A)).sum(axis=1)
    return _model.from_csr(ip, cells % S, probs, reward, model.discount, [("policy", 1, 1)],
                           initial=np.asarray(model.initial),
                           name=model.name + " under a stochastic policy")
