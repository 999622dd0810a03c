"""solve / evaluate / simulate / compare against an independent dense numpy solve."""
import pickle
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import apsolve
from conftest import BUILD, SOURCE
from reference import persistent_optimum, random_model

CASES = [  # (S, sizes, persistence, discount)
    (6, [3], [1], 0.9),
    (8, [2, 2], [2, 3], 0.95),
    (5, [2, 3], [1, 2], 0.8),
    (7, [2, 2, 2], [1, 2, 4], 0.9),
]


@pytest.mark.parametrize("S, sizes, persistence, discount", CASES)
@pytest.mark.parametrize("method, evaluation", [("ap-pi", "sweeps"), ("ap-pi", "direct"),
                                                ("ap-pi", "krylov"), ("ap-vi", None)])
def test_optimum_matches_dense_reference(S, sizes, persistence, discount, method, evaluation):
    rng = np.random.default_rng(S * 31 + len(sizes))
    A = int(np.prod(sizes))
    P, R = random_model(rng, S, A)
    initial = rng.random(S)
    initial /= initial.sum()
    factors = [(f"f{k}", n, c) for k, (n, c) in enumerate(zip(sizes, persistence))]
    m = apsolve.model(P, R, discount, factors=factors, initial=initial)
    r = apsolve.solve(m, method=method, evaluation=evaluation, tolerance=1e-9, threads=1)
    v_star = persistent_optimum(P, R, discount, sizes, persistence)
    assert r.converged and r.status == "converged"
    assert r.error_bound <= 1e-9
    assert np.max(np.abs(r.values - v_star)) <= r.error_bound + 1e-11
    assert abs(r.objective - initial @ v_star) <= r.error_bound + 1e-11
    assert len(r.policy) == m.period
    for t, table in enumerate(r.policy):
        free = [t % c == 0 for c in persistence]
        fixed = int(np.prod([n for n, f in zip(sizes, free) if not f]))
        assert table.shape == (S, fixed)
    # The policy's exact value is the optimum.
    ev = apsolve.evaluate(m, r, tolerance=1e-10)
    assert np.max(np.abs(ev.values - v_star)) <= ev.error_bound + r.error_bound + 1e-10
    if method == "ap-pi":
        assert r.history and r.history[-1].iteration == r.iterations


def test_baselines_against_reference():
    rng = np.random.default_rng(11)
    P, R = random_model(rng, 6, 4)
    m = apsolve.model(P, R, 0.9, factors=[("x", 2, 2), ("y", 2, 3)])
    v_star = persistent_optimum(P, R, 0.9, [2, 2], [2, 3])
    for method in ("augmented", "augmented-history"):  # Theorem 3: the same optimum
        r = apsolve.solve(m, method=method, tolerance=1e-10)
        assert r.error_bound is None and r.converged
        assert abs(r.objective - v_star[0]) <= 1e-8
    for method in ("exhaustive", "naive", "stationary"):
        r = apsolve.solve(m, method=method, tolerance=1e-10)
        assert r.objective <= v_star[0] + 1e-8
        # Each baseline's objective is the exact value of its policy.
        ev = apsolve.evaluate(m, r.policy, tolerance=1e-11)
        assert abs(ev.objective - r.objective) <= 1e-8


def test_compare_rows():
    rng = np.random.default_rng(12)
    P, R = random_model(rng, 5, 4)
    m = apsolve.model(P, R, 0.9, factors=[("x", 2, 2), ("y", 2, 3)])
    rows = apsolve.compare(m)
    assert [r["method"] for r in rows] == ["ap-pi"] + list(apsolve.METHODS[2:])
    assert rows[0]["gap"] == 0
    v_star = persistent_optimum(P, R, 0.9, [2, 2], [2, 3])
    for r in rows:
        assert r["objective"] <= v_star[0] + 1e-7
        assert abs(r["gap"] - (rows[0]["objective"] - r["objective"])) < 1e-15
    text = apsolve.table(rows)
    assert text.splitlines()[1].startswith("ap-pi")


def test_iteration_limit_is_not_overridden():
    rng = np.random.default_rng(13)
    P, R = random_model(rng, 30, 4)
    m = apsolve.model(P, R, 0.99, persistence=3)
    r = apsolve.solve(m, method="ap-vi", max_iterations=2)
    assert r.status == "iteration limit reached" and not r.converged and r.iterations == 2


def test_simulation_agrees_with_exact_value():
    rng = np.random.default_rng(14)
    P, R = random_model(rng, 6, 4)
    m = apsolve.model(P, R, 0.9, factors=[("x", 2, 2), ("y", 2, 3)])
    r = apsolve.solve(m)
    sim = apsolve.simulate(m, r, episodes=4000, horizon=300, seed=5)
    slack = sim.truncation_bound + r.error_bound
    assert sim.ci_low - slack <= r.objective <= sim.ci_high + slack
    assert sim.episodes == 4000 and sim.std_error > 0


def test_results_pickle():
    rng = np.random.default_rng(15)
    P, R = random_model(rng, 4, 2)
    r = apsolve.solve(apsolve.model(P, R, 0.9, persistence=2))
    back = pickle.loads(pickle.dumps(r))
    assert back.objective == r.objective and back.status == r.status
    np.testing.assert_array_equal(back.values, r.values)
    for a, b in zip(back.policy, r.policy):
        np.testing.assert_array_equal(a, b)
    assert back.history == r.history


def test_bad_policy_and_options():
    rng = np.random.default_rng(16)
    P, R = random_model(rng, 4, 4)
    m = apsolve.model(P, R, 0.9, factors=[("x", 2, 2), ("y", 2, 1)])
    r = apsolve.solve(m)
    with pytest.raises(ValueError, match="^the policy has 1 phases, the period is 2$"):
        apsolve.evaluate(m, r.policy[:1])
    with pytest.raises(ValueError, match="^a policy is one integer array per phase, got float64$"):
        apsolve.evaluate(m, [t.astype(float) for t in r.policy])
    broken = [t.copy() for t in r.policy]
    broken[1][:] = 3 - broken[1]  # flips the fixed factor x
    with pytest.raises(ValueError, match="changes a factor that is not free at that phase"):
        apsolve.evaluate(m, broken)
    with pytest.raises(ValueError, match="method must be one of"):
        apsolve.solve(m, method="qlearning")
    with pytest.raises(ValueError, match="evaluation must be"):
        apsolve.solve(m, evaluation="exact")
    # AP-VI refuses what it would otherwise ignore: an evaluation method and an initial policy.
    with pytest.raises(ValueError, match=r"AP-VI .* an evaluation method \(sweeps\)"):
        apsolve.solve(m, method="ap-vi", evaluation="sweeps")
    with pytest.raises(ValueError, match=r"AP-VI .* an initial-policy seed \(3\)"):
        apsolve.solve(m, method="ap-vi", seed=3)


def endless_model():
    """A solve that cannot finish on any machine (tests/endless_model.py): every state is
    absorbing with its own reward, so nothing mixes and the certified bound shrinks only as
    gamma^L per cycle; at gamma = 1 - 1e-9, 1e-6 takes some 10^9 AP-VI cycles of 240,000 rows,
    and the rounding allowance stays far below the bound, so the precision limit never ends it.
    An interrupt test that waits for a wall-clock time therefore always finds it running."""
    rng = np.random.default_rng(17)
    S, A = 60000, 4
    indptr = np.arange(S * A + 1)
    indices = np.repeat(np.arange(S), A)
    return apsolve.from_csr(indptr, indices, np.ones(S * A), rng.random(S * A), 1 - 1e-9,
                            factors=[("x", 2, 2), ("y", 2, 3)])


def test_gil_is_released_during_a_solve():
    m = endless_model()
    done = threading.Event()
    ticks = 0

    def work():  # 2,000 cycles of 6 sweeps over 240,000 rows: seconds, on any machine
        apsolve.solve(m, method="ap-vi", max_iterations=2000, threads=1)
        done.set()

    thread = threading.Thread(target=work)
    thread.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    thread.join()
    assert ticks > 20  # the main thread kept running Python code throughout


def test_ctrl_c_raises_keyboard_interrupt_and_the_interpreter_goes_on():
    # SIGINT is sent only once the solve has reported progress (it has started), by a thread
    # that waits for that report, on a model that cannot finish: so the signal always lands
    # inside the solve, while C++ runs without the GIL or while the callback runs, on any
    # machine. How long it took is not asserted (the machine's speed); an endless solve that
    # ignored the signal is caught by the subprocess timeout.
    script = textwrap.dedent(f"""
        import os, signal, sys, threading
        sys.path[:0] = [{str(BUILD / 'python')!r}, {str(SOURCE / 'tests' / 'python')!r}]
        import apsolve
        from test_solve import endless_model
        m = endless_model()
        started = threading.Event()
        def interrupt():
            started.wait()
            os.kill(os.getpid(), signal.SIGINT)
        threading.Thread(target=interrupt).start()
        r = None
        try:
            r = apsolve.solve(m, method="ap-vi", tolerance=1e-6, max_iterations=10**15,
                              max_sweeps=10**15, progress=lambda p: started.set())
            print("not interrupted", r.status)
        except KeyboardInterrupt:
            print("KeyboardInterrupt after progress" if started.is_set() else "too early")
        print("result", r)
        r = apsolve.solve(apsolve.model([[[1.0]]], [[1.0]], 0.5))
        print("objective", round(r.objective, 6))
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    # The interrupt, no partial result, and the interpreter and the library still work.
    assert proc.stdout.splitlines() == ["KeyboardInterrupt after progress", "result None",
                                        "objective 2.0"], proc.stdout


class StopSolve(Exception):
    pass


def test_progress_reports_rise_and_an_exception_from_the_callback_propagates():
    m = endless_model()  # never converges: the callback's exception is what ends it
    reports = []

    def callback(p):
        reports.append(p)
        if len(reports) == 3:
            raise StopSolve("enough")

    with pytest.raises(StopSolve, match="enough"):
        apsolve.solve(m, method="ap-vi", tolerance=1e-6, max_iterations=10**15,
                      max_sweeps=10**15, threads=1, progress=callback)
    assert len(reports) == 3  # not called again after it raised
    assert all(isinstance(p, apsolve.Progress) and p.method == "ap-vi" for p in reports)
    for before, after in zip(reports, reports[1:]):
        assert after.iteration > before.iteration and after.sweeps > before.sweeps
        assert after.seconds >= before.seconds + 0.1  # ten reports a second at most
    assert all(0 < p.residual < p.bound < float("inf") for p in reports)
    # The model and the interpreter are fine afterwards.
    assert apsolve.solve(m, method="ap-vi", max_iterations=2, threads=1).iterations == 2


def test_a_progress_callback_sees_the_solve_and_changes_nothing():
    rng = np.random.default_rng(5)
    P, R = random_model(rng, 8, 4)
    m = apsolve.model(P, R, 0.95, factors=[("x", 2, 2), ("y", 2, 3)])
    reports = []
    with_callback = apsolve.solve(m, tolerance=1e-10, threads=1, progress=reports.append)
    plain = apsolve.solve(m, tolerance=1e-10, threads=1)
    # The first report always comes (no delay); it is AP-PI's first iteration.
    assert reports and reports[0].method == "ap-pi" and reports[0].iteration == 1
    assert reports[-1].iteration <= with_callback.iterations
    np.testing.assert_array_equal(with_callback.values, plain.values)
    assert (with_callback.iterations, with_callback.sweeps) == (plain.iterations, plain.sweeps)
    # evaluate, compare and check report through the same callback.
    seen = []
    apsolve.evaluate(m, plain, evaluation="sweeps", progress=seen.append)
    assert seen and seen[0].method == "evaluation"
    seen.clear()
    apsolve.compare(m, progress=seen.append)
    assert seen[0].method == "ap-pi" and len({p.method for p in seen}) > 1
    seen.clear()
    apsolve.check(apsolve.model(P, R, None), "Rmax=? [ LRA ]", progress=seen.append)
    assert seen and seen[0].method == "relative value iteration"
    with pytest.raises(TypeError, match="progress must be callable"):
        apsolve.solve(m, progress=3)
