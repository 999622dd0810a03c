"""Solve, evaluate, simulate and compare: thin wrappers over the C++ library's solvers.

Results are plain dataclasses of numpy arrays and numbers, so they pickle and print.
"""
import json
from collections import namedtuple
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from . import _apsolve

METHODS = ("ap-pi", "ap-vi") + tuple(_apsolve.baseline_names())

IterationRecord = namedtuple("IterationRecord",
                             "iteration sweeps changed residual bound seconds")
IterationRecord.__doc__ = ("One outer iteration: AP-PI improvement or AP-VI cycle, the evaluation "
                           "cycles so far, policy entries changed, residual, certified bound, "
                           "seconds so far")

Progress = namedtuple("Progress", "method iteration sweeps residual bound changed seconds")
Progress.__doc__ = ("A progress report (the CLI's --progress line): the method running, its outer "
                    "iteration (a property: its sweep), the evaluation sweeps so far, residual, "
                    "certified bound (a property: the enclosure's width, both), policy entries "
                    "changed (AP-PI), seconds since the method started")


def _progress(callback):
    """The extension's progress argument: `callback` receives Progress tuples."""
    if callback is None:
        return None
    if not callable(callback):
        raise TypeError(f"progress must be callable or None, got {type(callback).__name__}")
    return lambda *report: callback(Progress(*report))


@dataclass
class Result:
    """What a solve returns (the fields of ap-solution/1).

    policy: one uint32 array per phase t = 0..L-1, shape (S, X_t), policy[t][s, x] = the joint
    action executed at phase t in state s when the fixed factors' values (their mixed-radix
    number, factor order) are x; X_0 = 1, so policy[0][:, 0] is the action at phase 0.
    error_bound: certified bound on max_s |V(s) - V*(s)| (None for a baseline, whose
    evaluation_error_bound bounds the error of its own objective).
    eliminated_entries: transition entries AP-PI's improvements skipped under elimination=True.
    """
    method: str
    status: str
    converged: bool
    values: np.ndarray
    objective: float
    error_bound: Optional[float]
    policy: List[np.ndarray]
    iterations: int
    seconds: float
    history: List[IterationRecord] = field(default_factory=list)
    evaluation: str = "none"
    sweeps: int = 0
    evaluation_seconds: float = 0.0
    improvement_seconds: float = 0.0
    evaluation_error_bound: Optional[float] = None
    eliminated_entries: int = 0
    policy_exact: bool = True
    solved: Optional[dict] = None
    extra: dict = field(default_factory=dict)


@dataclass
class Evaluation:
    """The exact value of a given policy (apsolve evaluate)."""
    status: str
    converged: bool
    values: np.ndarray
    objective: float
    error_bound: float
    sweeps: int
    seconds: float


@dataclass
class Simulation:
    """Monte Carlo execution as App. D prescribes (apsolve simulate)."""
    mean: float
    std_error: float
    ci_low: float
    ci_high: float
    truncation_bound: float
    episodes: int
    horizon: int


_DEFAULTS = _apsolve.defaults()


def solve(model, method="ap-pi", evaluation=None, tolerance=None, threads=None,
          max_iterations=None, max_sweeps=None, seed=None, memory_limit=None, budget=None,
          elimination=None, progress=None):
    """Solve `model` for the optimal L-periodic policy (ap-pi, ap-vi) or run a baseline.

    Every keyword left None takes the library's default, exactly as the CLI does:
    method: one of METHODS ({method}). evaluation (AP-PI): auto, sweeps, direct or krylov
    (default {evaluation}: sweeps or krylov, chosen from gamma^L and the rows). tolerance:
    target for the certified bound (default {tolerance:g}). max_iterations, max_sweeps: caps,
    never overridden (default: what the tolerance needs at contraction gamma^L); hitting one
    returns status "iteration limit reached" and converged False. threads: 1 to {max_threads}
    (default: all cores). memory_limit: bytes (default 3/4 of RAM, here {memory_limit}).
    seed: AP-PI's random initial policy; the stationary baseline's search. budget (baselines):
    bytes the built problem may take (default: the memory limit). elimination (AP-PI): action
    elimination in the improvement, True or False (default {elimination}; the CLI's
    --elimination; the policy and the certified bound are the same either way, up to ties).
    AP-VI has no evaluation, no initial policy and no elimination, and raises ValueError when
    given one; a baseline refuses elimination too; every refusal of the CLI
    (a model whose values would overflow, options a method does not use) is a ValueError.
    The GIL is released; Ctrl-C stops the solve and raises KeyboardInterrupt.
    progress: None or a callable given an apsolve.Progress at the first outer iteration and then
    at most ten times a second, with the GIL held; an exception it raises stops the solve and
    propagates from solve().
    """
    d = _apsolve.solve(model, method, evaluation, tolerance, max_iterations, max_sweeps, threads,
                       seed, memory_limit, budget, elimination, _progress(progress))
    if "history" in d:
        d["history"] = [IterationRecord(int(r[0]), int(r[1]), int(r[2]), r[3], r[4], r[5])
                        for r in d["history"].tolist()]
    if "extra" in d:
        d["extra"] = json.loads(d["extra"])
    return Result(**d)


solve.__doc__ = solve.__doc__.format(**_DEFAULTS)


@dataclass
class PropertyCheck:
    """A property's answer (apsolve --property): the result at the initial distribution and its
    certified enclosure `bounds`; per state (phase 0) the value and its enclosure; the
    optimising L-periodic policy (Result.policy's layout) and, for step-bounded properties
    (F<=k, U<=k, C<=k), `step_policy`: one table per step i, shape (S, X_{i mod L}). An infinite
    value is inf. For LRA: `recurrent_classes` of the chain `policy` induces and, when it has
    one (unichain), that policy's exact gain `policy_gain` and relative values (bias)
    `relative_values[s]` at phase 0, h + g = R + P h normalised h[0] = 0 (one sparse LU solve);
    multichain: policy_gain nan and relative_values None. Other properties: all three None."""
    property: str
    result: float
    bounds: tuple
    values: np.ndarray
    lower_values: np.ndarray
    upper_values: np.ndarray
    policy: List[np.ndarray]
    step_policy: List[np.ndarray]
    status: str
    converged: bool
    iterations: int
    seconds: float
    product_nodes: int
    recurrent_classes: Optional[int] = None
    policy_gain: Optional[float] = None
    relative_values: Optional[np.ndarray] = None
    stopping_rule: Optional[dict] = None


def check(model, property, tolerance=None, max_iterations=None, threads=None, memory_limit=None,
          progress=None, relative=False):
    """Check a property over the c-persistent policies, in PRISM/Storm syntax, e.g.
    check(m, 'Pmax=? [ F "goal" ]'): reachability (F, U, F<=k, U<=k), expected reward until a goal
    (R [F]), cumulative reward (C<=k) and long-run average (LRA, S); docs/cli.md lists the syntax.

    tolerance bounds the enclosure's width (default {tolerance:g}); relative=True reads it per
    state as a fraction of the value (Storm's --relative); `stopping_rule` says which rule was
    asked for and whether it was met (status "tolerance below certifiable precision" where
    doubles cannot certify it, docs/algorithms.md). A malformed property or an
    undefined label is an apsolve.InputError (a ValueError) naming the column. The model's labels
    come from the file or from model(..., labels=...); "init" and "deadlock" are predefined.
    progress: as for solve(), once per sweep at most ten times a second.
    """
    return PropertyCheck(**_apsolve.check(model, property, tolerance, max_iterations, threads,
                                          memory_limit, progress=_progress(progress), relative=relative))


check.__doc__ = check.__doc__.format(**_DEFAULTS)


def _policy_tables(policy):
    return policy.policy if isinstance(policy, Result) else policy


def evaluate(model, policy, tolerance=None, threads=None, max_sweeps=None, memory_limit=None,
             evaluation=None, progress=None):
    """The exact value V^pi of an L-periodic policy (a Result or one array per phase).

    The keywords are solve()'s, with the library's defaults (tolerance {tolerance:g},
    evaluation {evaluation}); tolerance bounds max_s |V(s) - V^pi(s)|; progress as for solve().
    """
    return Evaluation(**_apsolve.evaluate(model, _policy_tables(policy), evaluation, tolerance,
                                          max_sweeps, threads, memory_limit, _progress(progress)))


evaluate.__doc__ = evaluate.__doc__.format(**_DEFAULTS)


def simulate(model, policy, episodes=None, horizon=None, seed=None):
    """Mean discounted return of `episodes` runs of `horizon` steps, with a 95% interval.

    None takes the library's defaults, as the CLI's simulate does: {episodes} episodes of
    {horizon} steps, seed {seed}.
    """
    return Simulation(**_apsolve.simulate(model, _policy_tables(policy), episodes, horizon, seed))


simulate.__doc__ = simulate.__doc__.format(**_DEFAULTS)


def compare(model, tolerance=None, max_iterations=None, threads=None, seed=None, budget=None,
            elimination=None, progress=None):
    """AP-PI and every baseline, one dict per method (the rows of apsolve --compare).

    The keywords are solve()'s, with the library's defaults; budget bounds every method and
    elimination applies to AP-PI's row (default {elimination}).
    Keys: method, objective, gap (AP-PI's objective minus this one), relative_gap, states,
    actions, entries (the size of what the method solved), seconds, converged; or method and
    skipped (why it did not fit the budget). pandas.DataFrame(rows) makes a table of them.
    progress: as for solve(), for each method in turn (Progress.method names it).
    """
    return _apsolve.compare(model, tolerance, max_iterations, threads, seed, budget, elimination,
                            _progress(progress))


compare.__doc__ = compare.__doc__.format(**_DEFAULTS)


def table(rows):
    """compare()'s rows as text, one line per method."""
    lines = [f"{'method':<18} {'objective':>14} {'gap':>12} {'states':>9} {'actions':>10} "
             f"{'time s':>9}"]
    for r in rows:
        if "skipped" in r:
            lines.append(f"{r['method']:<18} skipped: {r['skipped']}")
            continue
        lines.append(f"{r['method']:<18} {r['objective']:>14.8g} {r['gap']:>12.4g} "
                     f"{r['states']:>9} {r['actions']:>10} {r['seconds']:>9.3f}"
                     + ("" if r["converged"] else "  (not converged)"))
    return "\n".join(lines)
