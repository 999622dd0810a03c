"""Models from arrays: pymdptoolbox's (P, R) layouts and apsolve's own row-grouped CSR.

Shapes and dtypes are checked here; every value (discount, factors, persistence, initial
distribution, probabilities, row sums, rewards) is checked by the C++ loader's own rules, which
report it in the loader's words at the array index: ``P[3][17, 4]: a probability must not be
negative, got -0.1``.
"""
import numpy as np

from . import _apsolve

_INDEX = np.int64
_REAL = np.float64


def _is_explicit(path):
    name = str(path)[:-3] if str(path).endswith(".gz") else str(path)
    return name.endswith((".tra", ".drn"))


def load(path, memory_limit=None):
    """Load a model like the CLI: fa-mdp/1 (JSON, CBOR or MessagePack by the file ending), or an
    explicit model (a name ending in .tra or .drn, optionally .gz: ``load_explicit`` without
    companion files)."""
    if _is_explicit(path):
        return load_explicit(path, memory_limit=memory_limit)
    return _apsolve.load(str(path), memory_limit)


def load_explicit(transitions, labels=None, state_rewards=None, transition_rewards=None, states=None,
                  reward_model=None, persistence=None, memory_limit=None):
    """Load PRISM's or Storm's explicit files (``transitions``: the .tra, with the companions
    ``labels`` .lab, ``state_rewards`` .srew, ``transition_rewards`` .trew and ``states`` .sta) or
    a Storm DRN file (``transitions``: the .drn; ``reward_model``: which of its reward models
    gives R), each dialect told by the content, through the CLI's reader (docs/formats.md);
    ``persistence``: one positive integer per action factor, as ``--persistence``."""
    def text(p):
        return "" if p is None else str(p)
    if persistence is None:
        c = []
    else:
        c = [int(x) for x in (persistence if hasattr(persistence, "__iter__") else [persistence])]
    return _apsolve.load_explicit(str(transitions), text(labels), text(state_rewards), text(transition_rewards),
                                  text(states), text(reward_model), c, memory_limit)


def _array(name, value, kinds):
    a = np.asarray(value)
    if a.dtype.kind not in kinds:
        wanted = "integers" if kinds == "iu" else "real numbers"
        raise ValueError(f"{name} must hold {wanted}, got dtype {a.dtype}")
    return a


def _real(name, value):
    return _array(name, value, "fiu")


def _factor_list(factors, persistence, actions):
    """[(name, values, persistence)] from a factor list, or one factor with `persistence`."""
    if factors is None:
        if actions is None:
            raise ValueError("factors are required: [(name, values, persistence), ...]")
        c = 1 if persistence is None else persistence
        if not isinstance(c, (int, np.integer)):
            raise ValueError("persistence must be one integer for the single action factor; "
                             "give several factors as factors=[(name, values, persistence), ...]")
        factors = [("a", actions, c)]
    elif persistence is not None:
        raise ValueError("give persistence inside factors=[(name, values, persistence), ...] "
                         "or as persistence= for a single factor, not both")
    out = []
    for k, f in enumerate(factors):
        if not isinstance(f, (tuple, list)) or len(f) not in (2, 3):
            raise ValueError(f"factors[{k}] must be (name, values) or (name, values, persistence), "
                             f"got {f!r}")
        entry = {"name": f[0], "values": list(f[1]) if isinstance(f[1], (list, tuple)) else f[1]}
        if len(f) == 3:
            entry["persistence"] = f[2]
        out.append(entry)
    return out


def _joint_actions(factors):
    """|A|, or None when a factor's values are not a positive count or a non-empty list (the
    loader then reports it)."""
    n = 1
    for f in factors:
        v = f["values"]
        if isinstance(v, list) and v:
            n *= len(v)
        elif isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > 0:
            n *= int(v)
        else:
            return None
    return n


def _header_error(header):
    """Raises the loader's error for a header that cannot describe any model."""
    _apsolve.build_model(dict(header, states=1), np.zeros(2, dtype=_INDEX),
                         np.zeros(0, dtype=_INDEX), np.zeros(0), np.zeros(1), None)


def _labels(labels):
    """{name: states} for fa-mdp/1's `labels` (the loader checks names and references)."""
    if not isinstance(labels, dict):
        raise ValueError(f"labels must be a dict label name -> list of states, got {labels!r}")
    out = {}
    for key, states in labels.items():
        states = states.tolist() if isinstance(states, np.ndarray) else list(states)
        out[key] = [int(v) if isinstance(v, (int, np.integer)) else v for v in states]
    return out


def _header(discount, factors, states, initial, name, description, labels=None):
    header = {"name": name, "description": description, "factors": factors}
    if discount is not None:  # None: an undiscounted model (fa-mdp/1 without `discount`)
        header["discount"] = discount
    if labels is not None:
        header["labels"] = _labels(labels)
    if isinstance(states, (list, tuple)):
        header["states"] = list(states)
        names = list(states)
    else:
        header["states"] = states
        names = None
    if initial is not None:
        if isinstance(initial, dict):
            header["initial"] = dict(initial)
        else:
            p = _real("initial", initial)
            n = len(names) if names is not None else states
            if p.shape != (n,):
                raise ValueError(f"initial has shape {p.shape}; expected (S,) = ({n},)")
            p = p.astype(_REAL, copy=False)
            keys = names if names is not None else [str(i) for i in range(n)]
            header["initial"] = {keys[i]: float(p[i]) for i in np.flatnonzero(p != 0)}
    return header


def _available(available, S, A):
    """The availability mask as S*A booleans (None: every pair available)."""
    if available is None:
        return None
    mask = np.asarray(available, dtype=bool)
    if mask.shape not in ((S, A), (S * A,)):
        raise ValueError(f"available must have shape ({S}, {A}) or ({S * A},), got {mask.shape}")
    return np.ascontiguousarray(mask.reshape(S * A))


def from_csr(indptr, indices, data, reward, discount, factors, initial=None, states=None,
             name="arrays", description="", where=None, labels=None, available=None):
    """A model from apsolve's row-grouped CSR: row s*A + a holds the successors of (s, a).

    indptr (S*A + 1), indices and data (one entry per successor) and reward (S*A, the expected
    R(s, a)). factors: [(name, values, persistence)], values a count or a list of names; the
    joint action a follows fa-mdp/1's order (first factor most significant). int64 index arrays
    and float64 value arrays are read in place; other integer or float dtypes are converted
    first. The Model owns its arrays, so they are copied once into it (model.indptr etc. are
    read-only views of the model's copy). labels: {name: states}, fa-mdp/1's `labels`.
    available: (S, A) or (S*A,) booleans, False where a pair is not available (fa-mdp/1's
    "next": null); those rows' entries and rewards are dropped. Default: every pair.
    """
    factors = _factor_list(factors, None, None)
    A = _joint_actions(factors)
    if A is None:
        _header_error(_header(discount, factors, 1, None, name, description))
    indptr = _array("indptr", indptr, "iu")
    indices = _array("indices", indices, "iu")
    data = _real("data", data)
    reward = _real("reward", reward)
    for label, a in (("indptr", indptr), ("indices", indices), ("data", data), ("reward", reward)):
        if a.ndim != 1:
            raise ValueError(f"{label} must be one-dimensional, got shape {a.shape}")
    rows = indptr.shape[0] - 1
    if rows < 1 or A < 1 or rows % A:
        raise ValueError(f"indptr has {indptr.shape[0]} entries: S*A + 1 with A = {A} joint "
                         "actions needs a multiple of A plus one")
    S = rows // A
    if states is not None and isinstance(states, (list, tuple)) and len(states) != S:
        raise ValueError(f"{len(states)} state names for {S} states")
    header = _header(discount, factors, states if states is not None else S, initial, name,
                     description, labels)
    if where is None:
        def where(kind, row, entry, column):
            s, a = divmod(row, A)
            if kind == "reward":
                return f"reward[{row}] (state {s}, action {a})"
            if kind == "sum":
                return f"data[indptr[{row}]:indptr[{row + 1}]] (state {s}, action {a})"
            array = "indices" if kind == "column" else "data"
            return f"{array}[{entry}] (state {s}, action {a})"
    return _apsolve.build_model(header, np.ascontiguousarray(indptr, dtype=_INDEX),
                                np.ascontiguousarray(indices, dtype=_INDEX),
                                np.ascontiguousarray(data, dtype=_REAL),
                                np.ascontiguousarray(reward, dtype=_REAL), where,
                                _available(available, S, A))


def _is_sparse(x):
    return hasattr(x, "tocsr") and hasattr(x, "nnz")


def _sparse_rows(P):
    """P as a list of scipy.sparse matrices: (A, S, indptr, indices, data)."""
    from scipy import sparse
    mats = []
    for a, m in enumerate(P):
        m = sparse.csr_matrix(m if _is_sparse(m) else _real(f"P[{a}]", m))
        if m.dtype.kind not in "fiu":
            raise ValueError(f"P[{a}] must hold real numbers, got dtype {m.dtype}")
        mats.append(m)
    A, S = len(mats), mats[0].shape[0]
    for a, m in enumerate(mats):
        if m.shape != (S, S):
            raise ValueError(f"P[{a}] has shape {m.shape}; every P[a] must be (S, S) = ({S}, {S})")
    rows = sparse.vstack(mats, format="csr")[np.arange(A * S).reshape(A, S).T.ravel()]
    return A, S, rows.indptr, rows.indices, rows.data


def per_action(x):
    """P or R as a list of per-action items when given as a list, tuple, dict (keys 0..A-1)
    or one-dimensional object array (pymdptoolbox's containers); None for a plain array."""
    if isinstance(x, dict):
        missing = [a for a in range(len(x)) if a not in x]
        if missing:
            raise ValueError(f"a dict of per-action matrices needs the keys 0 to {len(x) - 1}; "
                             f"{missing[0]} is missing")
        return [x[a] for a in range(len(x))]
    if isinstance(x, (list, tuple)):
        return list(x)
    if isinstance(x, np.ndarray) and x.dtype == object and x.ndim == 1:
        return list(x)
    return None


def _transition_rows(P):
    """(A, S, indptr, indices, data) with row s*A + a = P[a][s, :]."""
    items = per_action(P)
    if items is not None:
        if len(items) == 0:
            raise ValueError("P lists no action")
        if any(_is_sparse(m) for m in items):
            return _sparse_rows(items)
        mats = [_real(f"P[{a}]", m) for a, m in enumerate(items)]
        for a, m in enumerate(mats):
            if m.shape != mats[0].shape or m.ndim != 2:
                raise ValueError(f"P[{a}] has shape {m.shape}; every P[a] must be (S, S)")
        P = np.stack(mats)
    P = _real("P", P)
    if P.ndim != 3 or P.shape[1] != P.shape[2]:
        raise ValueError(f"P has shape {P.shape}; expected (A, S, S)")
    A, S = P.shape[0], P.shape[1]
    flat = P.transpose(1, 0, 2).reshape(S * A, S)
    mask = flat != 0  # NaN and negative entries stay, for the loader's checks
    indptr = np.zeros(S * A + 1, dtype=_INDEX)
    np.cumsum(mask.sum(axis=1), out=indptr[1:])
    return A, S, indptr, np.nonzero(mask)[1], flat[mask]


def _reward_rows(R, P, A, S):
    """(reward per row s*A + a, namer of a reward location (s, a) -> str).

    pymdptoolbox's layouts: (S, A) (dense or scipy.sparse); (S,) the same for every action;
    (A, S, S) per successor; A per-action items, each (S, S) per successor, (S,) or (1, S)
    per successor state, or (S, 1) per state (numpy broadcasting against P[a], as there).
    """
    items = per_action(R)
    if items is not None and len(items) == A and any(np.ndim(r) or _is_sparse(r) for r in items):
        return _expected_reward(items, P, A, S), lambda s, a: f"R[{a}][{s}, :]"
    if items is not None:
        R = _real("R", items)
    elif _is_sparse(R):
        R = R.toarray()
    R = _real("R", R)
    if R.ndim == 3:
        return _expected_reward(list(R), P, A, S), lambda s, a: f"R[{a}][{s}, :]"
    if R.shape == (S, A):
        return R.reshape(S * A), lambda s, a: f"R[{s}, {a}]"
    if R.shape == (S,):
        return np.repeat(R, A), lambda s, a: f"R[{s}]"
    raise ValueError(f"R has shape {R.shape}; expected (S, A) = ({S}, {A}), (S,) = ({S},) or "
                     f"(A, S, S) = ({A}, {S}, {S})")


def _expected_reward(R, P, A, S):
    """sum_s' P[a][s, s'] R[a][s, s'], with R[a] broadcast to (S, S) as numpy does."""
    if len(R) != A:
        raise ValueError(f"R lists {len(R)} actions but P has {A}")
    out = np.empty((S, A))
    for a in range(A):
        Ra, Pa = R[a], P[a]
        if _is_sparse(Ra):
            if Ra.shape != (S, S):
                Ra = Ra.toarray()
            else:
                Ra = Ra.tocoo()
                bad = np.flatnonzero(~np.isfinite(Ra.data))
                if len(bad):
                    j = bad[0]
                    raise ValueError(f"R[{a}][{Ra.row[j]}, {Ra.col[j]}]: " +
                                     _apsolve.finite_problem(float(Ra.data[j]), "reward"))
                from scipy import sparse
                prod = sparse.csr_matrix(Ra).multiply(sparse.csr_matrix(Pa))
                out[:, a] = np.asarray(prod.sum(axis=1)).ravel()
                continue
        Ra = _real(f"R[{a}]", Ra)
        if Ra.shape not in ((S, S), (S,), (1, S), (S, 1)):
            raise ValueError(f"R[{a}] has shape {Ra.shape}; expected (S, S) = ({S}, {S}) per "
                             f"successor, (S,) or (1, S) per successor state, (S, 1) per state")
        full = np.broadcast_to(np.asarray(Ra, dtype=_REAL), (S, S))
        bad = np.argwhere(~np.isfinite(full))
        if len(bad):
            i, j = bad[0]
            at = {(S, S): f"[{i}, {j}]", (S,): f"[{j}]", (1, S): f"[0, {j}]", (S, 1): f"[{i}, 0]"}
            raise ValueError(f"R[{a}]{at[Ra.shape]}: " +
                             _apsolve.finite_problem(float(full[i, j]), "reward"))
        if _is_sparse(Pa):
            out[:, a] = np.asarray(Pa.multiply(full).sum(axis=1)).ravel()
        else:
            out[:, a] = (np.asarray(Pa, dtype=_REAL) * full).sum(axis=1)
    return out.reshape(S * A)


def model(P, R, discount, factors=None, persistence=None, initial=None, states=None,
          name="arrays", description="", labels=None, available=None):
    """A model from pymdptoolbox's layouts.

    P: an (A, S, S) array, or A (S, S) matrices (numpy, numpy.matrix or scipy.sparse) in a
    list, tuple, dict or object array; P[a][s, s'].
    R: (S, A) (dense or sparse), (S,), (A, S, S), or A per-action items: (S, S) per successor,
    (S,) or (1, S) per successor state, (S, 1) per state (the model keeps the expected reward
    sum_s' P[a][s, s'] R[a][s, s']). persistence: one integer for a single action
    factor; or factors=[(name, values, persistence), ...] whose joint actions, first factor
    most significant, are P's A actions. initial: (S,) probabilities (default: state 0).
    labels: {name: states} (indices or state names), fa-mdp/1's `labels`.
    available: (S, A) booleans, False where state s does not offer action a (fa-mdp/1's
    "next": null); P's and R's entries there are ignored. Default: every pair.
    """
    A, S, indptr, indices, data = _transition_rows(P)
    factors = _factor_list(factors, persistence, A)
    if _joint_actions(factors) is None:
        _header_error(_header(discount, factors, S, None, name, description))
    if _joint_actions(factors) != A:
        raise ValueError(f"the factors give {_joint_actions(factors)} joint actions but P has {A}")
    items = per_action(P)
    Pm = items if items is not None else _real("P", P)
    reward, reward_at = _reward_rows(R, Pm, A, S)
    if states is not None and len(states) != S:
        raise ValueError(f"{len(states)} state names for {S} states")

    def where(kind, row, entry, column):
        s, a = divmod(row, A)
        if kind == "reward":
            return reward_at(s, a)
        if kind == "sum":
            return f"P[{a}][{s}, :]"
        return f"P[{a}][{s}, {column}]"

    header = _header(discount, factors, states if states is not None else S, initial, name,
                     description, labels)
    return _apsolve.build_model(header, np.ascontiguousarray(indptr, dtype=_INDEX),
                                np.ascontiguousarray(indices, dtype=_INDEX),
                                np.ascontiguousarray(data, dtype=_REAL),
                                np.ascontiguousarray(reward, dtype=_REAL), where,
                                _available(available, S, A))
