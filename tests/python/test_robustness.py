"""Robustness of the Python face (issue 36): a .fab cut short while it loads, Ctrl-C during a
simulation, and ValueErrors that name the argument for values JSON cannot hold."""
import os
import signal
import threading

import numpy as np
import pytest

import apsolve

FIGURE1 = os.path.join(os.environ.get("APSOLVE_SOURCE_DIR", "."), "models", "figure1.json")


def test_a_fab_truncated_while_it_loads_is_a_value_error_never_sigbus(tmp_path):
    # A random model of about 4 MB; the truncation races the load at several delays. Either
    # outcome is right (the load came first, or a ValueError naming the change or the
    # truncation); a SIGBUS would end this process, and the test with it.
    rng = np.random.default_rng(3)
    S, A = 3000, 4
    P = rng.random((A, S, S)) * (rng.random((A, S, S)) < 0.01)
    P[:, np.arange(S), np.arange(S)] += 1e-3
    P /= P.sum(axis=2, keepdims=True)
    m = apsolve.model(P, rng.random((S, A)), 0.9)
    original = tmp_path / "m.fab"
    m.save(str(original))
    size = original.stat().st_size
    outcomes = set()
    for delay in (0.0, 0.001, 0.003, 0.01, 0.03):
        path = tmp_path / "t.fab"
        path.write_bytes(original.read_bytes())
        cut = threading.Timer(delay, lambda: os.truncate(path, size // 2))
        cut.start()
        try:
            loaded = apsolve.load(str(path))
            assert loaded.num_states == S
            np.testing.assert_array_equal(loaded.data, m.data)
            outcomes.add("loaded")
        except ValueError as e:
            assert "changed while it was read" in str(e) or "truncated" in str(e), str(e)
            outcomes.add("refused")
        finally:
            cut.join()
    assert outcomes  # and the interpreter is still here


def test_ctrl_c_stops_a_simulation():
    # 10^10 steps would take minutes; SIGINT is sent until the main thread has the
    # KeyboardInterrupt, wherever the first one lands (before the call or inside it).
    m = apsolve.load(FIGURE1)
    r = apsolve.solve(m)
    done = threading.Event()

    def interrupt():
        while not done.wait(0.05):
            os.kill(os.getpid(), signal.SIGINT)

    sender = threading.Thread(target=interrupt)
    sender.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            apsolve.simulate(m, r, episodes=1_000_000, horizon=10_000)
    finally:
        done.set()
        sender.join()
    # The model and the interpreter are fine afterwards.
    assert apsolve.simulate(m, r, episodes=10, horizon=10).episodes == 10


def test_a_simulation_past_the_step_bound_is_a_value_error():
    m = apsolve.load(FIGURE1)
    r = apsolve.solve(m)
    with pytest.raises(ValueError, match="steps a simulation may take"):
        apsolve.simulate(m, r, episodes=100_000, horizon=100_001)


def test_values_json_cannot_hold_are_value_errors_naming_the_argument():
    P = np.array([[[1.0, 0.0], [0.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]]])
    R = np.ones((2, 2))
    with pytest.raises(ValueError, match=r"persistence.*out of range"):
        apsolve.model(P, R, 0.9, persistence=2**70)
    with pytest.raises(ValueError, match=r"states\[1\].*lone surrogate"):
        apsolve.model(P, R, 0.9, states=["a", "b\udc80"])
