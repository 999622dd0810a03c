"""apsolve.load_explicit and apsolve.load on explicit models: PRISM's files, Storm's dialect and
DRN through the C++ reader, with the values tests/test_explicit_reader.cpp derives by hand
(choose: Pmax [F goal] = 0.9, Rmax [F done] = 12.5; persistence 3: 0.225 and 7.25)."""
import pytest

import apsolve
from conftest import SOURCE

EX = SOURCE / "tests" / "explicit"


def prism(**kw):
    return apsolve.load_explicit(EX / "choose.tra", labels=EX / "choose.lab", state_rewards=EX / "choose.srew",
                                 transition_rewards=EX / "choose.trew", states=EX / "choose.sta", **kw)


def test_prism_files_with_their_values():
    m = prism()
    assert m.num_states == 4
    assert m.labels["goal"] == [3]
    assert apsolve.check(m, 'Pmax=? [ F "goal" ]').result == pytest.approx(0.9, abs=1e-9)
    assert apsolve.check(m, 'Rmax=? [ F "done" ]').result == pytest.approx(12.5, abs=1e-9)
    held = prism(persistence=3)
    assert held.period == 3
    assert apsolve.check(held, 'Pmax=? [ F "goal" ]').result == pytest.approx(0.225, abs=1e-9)
    assert apsolve.check(held, 'Rmax=? [ F "done" ]').result == pytest.approx(7.25, abs=1e-9)


def test_drn_and_the_auto_detecting_load():
    m = apsolve.load_explicit(EX / "choose.drn", reward_model="cost")
    assert apsolve.check(m, 'Rmax=? [ F "done" ]').result == pytest.approx(12.5, abs=1e-9)
    walk = apsolve.load(EX / "walk.drn")  # one file: load reads it as the CLI does
    assert apsolve.check(walk, 'P=? [ F "goal" ]', tolerance=1e-12).result == pytest.approx(1 / 3, abs=1e-9)


def test_refusals_name_the_file_and_line():
    with pytest.raises(apsolve.InputError, match="choose.drn.*choose one"):
        apsolve.load(EX / "choose.drn")
    with pytest.raises(apsolve.InputError, match=r"explicit-state-order.tra: at line 5"):
        apsolve.load(SOURCE / "tests" / "bad-models" / "explicit-state-order.tra")
    with pytest.raises(ValueError, match="--persistence"):
        prism(persistence=[3, 2])


def test_memory_limit_is_one_rule_for_loading_and_solving():
    figure1 = SOURCE / "models" / "figure1.json"
    for load in (lambda **kw: apsolve.load(figure1, **kw), lambda **kw: apsolve.load(EX / "walk.drn", **kw),
                 lambda **kw: apsolve.load_explicit(EX / "choose.tra", labels=EX / "choose.lab", **kw)):
        assert load(memory_limit=None).num_states == load().num_states  # None: the default
        with pytest.raises(ValueError, match="memory_limit must be a positive number of bytes"):
            load(memory_limit=0)
        assert load(memory_limit=1 << 30).num_states > 0
    with pytest.raises(apsolve.ResourceError, match="memory limit is 64 B"):
        apsolve.load(figure1, memory_limit=64)  # the explicit readers check every 2^20 entries
    with pytest.raises(ValueError, match="memory_limit must be a positive number of bytes"):
        apsolve.solve(apsolve.load(figure1), memory_limit=0)
