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


@dataclass
class Result:
    """What a solve returns (the fields of ap-solution/1).

    policy: one uint32 array per phase t = 0..L-1, shape (S, X_t), policy[t][s, x] = the joint
    action executed at phase t in state s when the fixed factors' values (their mixed-radix
    number, factor order) are x; X_0 = 1, so policy[0][:, 0] is the action at phase 0.
    error_bound: certified bound on max_s |V(s) - V*(s)| (None for a baseline, whose
    evaluation_error_bound bounds the error of its own objective).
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


def solve(model, method="ap-pi", evaluation=None, tolerance=1e-8, threads=0,
          max_iterations=1000, max_sweeps=10_000_000, seed=None, memory_limit=0, budget=0):
    """Solve `model` for the optimal L-periodic policy (ap-pi, ap-vi) or run a baseline.

    method: one of METHODS. evaluation (AP-PI): sweeps (None: the default), direct or krylov;
    AP-VI has no evaluation and no initial policy, and raises ValueError when given an
    evaluation or a seed. tolerance: target for
    the certified bound. max_iterations is never overridden: hitting it returns status
    "iteration limit reached" and converged False (status is the library's text). threads 0:
    OpenMP's default. The GIL is released;
    Ctrl-C stops the solve and raises KeyboardInterrupt.
    """
    d = _apsolve.solve(model, method, evaluation, tolerance, max_iterations, max_sweeps, threads,
                       seed, memory_limit, budget)
    if "history" in d:
        d["history"] = [IterationRecord(int(r[0]), int(r[1]), int(r[2]), r[3], r[4], r[5])
                        for r in d["history"].tolist()]
    if "extra" in d:
        d["extra"] = json.loads(d["extra"])
    return Result(**d)


def _policy_tables(policy):
    return policy.policy if isinstance(policy, Result) else policy


def evaluate(model, policy, tolerance=1e-8, threads=0, max_sweeps=10_000_000, memory_limit=0):
    """The exact value V^pi of an L-periodic policy (a Result or one array per phase)."""
    return Evaluation(**_apsolve.evaluate(model, _policy_tables(policy), tolerance, max_sweeps,
                                          threads, memory_limit))


def simulate(model, policy, episodes=1000, horizon=1000, seed=1):
    """Mean discounted return of `episodes` runs of `horizon` steps, with a 95% interval."""
    return Simulation(**_apsolve.simulate(model, _policy_tables(policy), episodes, horizon, seed))


def compare(model, tolerance=1e-8, max_iterations=1000, threads=0, seed=None, budget=0):
    """AP-PI and every baseline, one dict per method (the rows of apsolve --compare).

    Keys: method, objective, gap (AP-PI's objective minus this one), relative_gap, states,
    actions, entries (the size of what the method solved), seconds, converged; or method and
    skipped (why it did not fit the budget). pandas.DataFrame(rows) makes a table of them.
    """
    return _apsolve.compare(model, tolerance, max_iterations, threads, seed, budget)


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
