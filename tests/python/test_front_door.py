"""One front door (docs/algorithms.md, "The front door"): the CLI and the module, each with its
default options, give the same answer bit for bit, and refuse the same requests with the same
message."""
import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import apsolve
from conftest import BUILD, CLI, SOURCE

APGEN = BUILD / "bin" / "apgen"
MPI = BUILD / "bin" / "apsolve-mpi"
MPI_ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1"}


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    d = tmp_path_factory.mktemp("front-door")
    paths = {"figure1": SOURCE / "models" / "figure1.json"}
    for name, args in {
        "random-g099": ["--states", "80", "--sizes", "2,3", "--persistence", "1,2", "--successors", "3",
                        "--discount", "0.99", "--seed", "5"],
        "random-300": ["--states", "300", "--sizes", "2,2", "--persistence", "2,3", "--successors", "4",
                       "--discount", "0.95", "--seed", "11"],
    }.items():
        paths[name] = d / f"{name}.json"
        subprocess.run([str(APGEN), "random", *args, "-q", "-o", str(paths[name])], check=True)
    return paths


@pytest.mark.parametrize("method", ["ap-pi", "ap-vi"])
@pytest.mark.parametrize("name", ["figure1", "random-g099", "random-300"])
def test_cli_and_python_defaults_give_the_same_answer(models, name, method):
    proc = subprocess.run([str(CLI), str(models[name]), "--method", method, "-q", "-o", "-"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    sol = json.loads(proc.stdout)
    m = apsolve.load(str(models[name]))
    r = apsolve.solve(m, method=method)
    assert r.status == sol["status"]
    assert r.iterations == sol["iterations"]
    assert r.sweeps == sol["sweeps"]
    assert r.evaluation == sol["evaluation"]
    assert r.objective == sol["objective"]
    assert r.error_bound == sol["error_bound"]
    np.testing.assert_array_equal(r.values, [sol["values"][s] for s in m.states])
    for t, phase in enumerate(sol["policy"]["phases"]):
        np.testing.assert_array_equal(np.array(phase["actions"]), r.policy[t])


def overflowing_figure1(tmp_path):
    doc = json.loads((SOURCE / "models" / "figure1.json").read_text())
    doc["discount"] = 0.99
    for rule in doc["transitions"]:
        if "reward" in rule and rule["reward"]:
            rule["reward"] = 1e307
    path = tmp_path / "overflow.json"
    path.write_text(json.dumps(doc))
    return path


def cli_error(*args):
    proc = subprocess.run([str(CLI), *map(str, args), "-q"], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("error: "), proc.stderr
    return proc.stderr[len("error: "):].strip()


def test_a_model_whose_values_overflow_is_refused_alike(tmp_path):
    path = overflowing_figure1(tmp_path)
    message = cli_error(path)
    assert "would make the values overflow" in message
    with pytest.raises(ValueError) as e:
        apsolve.solve(apsolve.load(str(path)))
    # The module names the model (it has no path), the CLI the file; the problem is the same.
    assert str(e.value).split(": at /: ", 1)[1] == message.split(": at /: ", 1)[1]
    with pytest.raises(ValueError, match="would make the values overflow"):
        apsolve.evaluate(apsolve.load(str(path)), apsolve.solve(apsolve.load(str(SOURCE / "models" / "figure1.json"))))


def test_an_unused_option_is_refused_alike():
    figure1 = SOURCE / "models" / "figure1.json"
    message = cli_error(figure1, "--method", "ap-vi", "--evaluation", "krylov")
    with pytest.raises(ValueError) as e:
        apsolve.solve(apsolve.load(str(figure1)), method="ap-vi", evaluation="krylov")
    assert str(e.value) == message
    message = cli_error(figure1, "--method", "naive", "--evaluation", "sweeps")
    with pytest.raises(ValueError) as e:
        apsolve.solve(apsolve.load(str(figure1)), method="naive", evaluation="sweeps")
    assert str(e.value) == message


def test_the_faces_agree_on_what_is_valid():
    m = apsolve.load(str(SOURCE / "models" / "figure1.json"))
    for kwargs in ({"max_iterations": 0}, {"max_sweeps": 0}, {"threads": 10**6}, {"threads": 0},
                   {"tolerance": 0.0}, {"tolerance": float("nan")}, {"memory_limit": 0},
                   {"budget": 0, "method": "naive"}, {"budget": 1 << 20}):
        with pytest.raises(ValueError):
            apsolve.solve(m, **kwargs)


def test_help_shows_the_library_defaults():
    d = apsolve._apsolve.defaults()
    assert d["tolerance"] == 1e-8 and d["evaluation"] == "auto"
    assert f"default {d['tolerance']:g}" in apsolve.solve.__doc__
    assert "default auto" in apsolve.solve.__doc__
    assert d["elimination"] is False
    assert "elimination (AP-PI)" in apsolve.solve.__doc__ and "(default False;" in apsolve.solve.__doc__
    assert "elimination applies to AP-PI's row (default False)" in apsolve.compare.__doc__
    assert (d["episodes"], d["horizon"], d["seed"]) == (1000, 1000, 1)
    assert "1000 episodes of" in apsolve.simulate.__doc__ and "seed 1." in apsolve.simulate.__doc__
    m = apsolve.load(str(SOURCE / "models" / "figure1.json"))
    r = apsolve.solve(m)
    assert apsolve.simulate(m, r) == apsolve.simulate(m, r, episodes=1000, horizon=1000, seed=1)


def test_elimination_from_python_is_the_clis(models):
    proc = subprocess.run([str(CLI), str(models["random-300"]), "--elimination", "-q", "-o", "-"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    sol = json.loads(proc.stdout)
    m = apsolve.load(str(models["random-300"]))
    on, off, unset = (apsolve.solve(m, elimination=e) for e in (True, False, None))
    assert on.objective == sol["objective"] and on.iterations == sol["iterations"]
    assert on.error_bound == sol["error_bound"]
    for t, phase in enumerate(sol["policy"]["phases"]):
        np.testing.assert_array_equal(np.array(phase["actions"]), on.policy[t])
    # It ran: improvements skipped entries; unset is the library's default (off).
    assert on.eliminated_entries > 0 and off.eliminated_entries == unset.eliminated_entries == 0
    assert unset.objective == off.objective and unset.iterations == off.iterations
    assert abs(on.objective - off.objective) <= on.error_bound + off.error_bound
    rows = apsolve.compare(m, elimination=True)
    assert rows[0]["method"] == "ap-pi" and rows[0]["objective"] == on.objective
    for method in ("ap-vi", "naive"):
        message = cli_error(models["random-300"], "--method", method, "--elimination")
        with pytest.raises(ValueError) as e:
            apsolve.solve(m, method=method, elimination=True)
        assert str(e.value) == message


@pytest.mark.skipif(not MPI.exists(), reason="apsolve-mpi is not built (APSOLVE_WITH_PETSC=OFF)")
def test_apsolve_mpi_refuses_with_the_clis_message(tmp_path):
    path = overflowing_figure1(tmp_path)
    message = cli_error(path)
    mpiexec = shutil.which("mpiexec")
    assert mpiexec, "mpiexec not found"
    proc = subprocess.run([mpiexec, "--oversubscribe", "-n", "2", str(MPI), str(path), "-q"],
                          capture_output=True, text=True, timeout=120, env=MPI_ENV)
    assert proc.returncode == 2, proc.stderr
    assert re.search(r"error: (rank \d+: )?" + re.escape(message), proc.stderr), proc.stderr  # the rank that saw it
    figure1 = SOURCE / "models" / "figure1.json"
    message = cli_error(figure1, "--method", "ap-vi", "--evaluation", "krylov")
    proc = subprocess.run([mpiexec, "--oversubscribe", "-n", "2", str(MPI), str(figure1),
                           "--method", "ap-vi", "--evaluation", "krylov", "-q"], capture_output=True, text=True,
                          timeout=120, env=MPI_ENV)
    assert proc.returncode == 2, proc.stderr
    assert re.search(r"error: (rank \d+: )?" + re.escape(message), proc.stderr), proc.stderr  # the rank that saw it


def figure1_with_goal(tmp_path):
    return SOURCE / "models" / "figure1.json"  # it labels s3 "goal"


@pytest.mark.parametrize("text", ['Pmax=? [ F "goal" ]', 'Pmax=? [ F<=5 "goal" ]', 'Pmax=? [ F<=6 "goal" ]',
                                  'Rmax=? [ C<=10 ]', 'Rmax=? [ LRA ]', 'Pmin=? [ F "goal" ]'])
def test_a_property_from_the_cli_and_from_python(tmp_path, text):
    """Figure 1 under persistence (2, 3): s3 is reached surely, but not before step 6 (reward 1 per
    step in s3 from step 6 on: C<=10 collects 4)."""
    path = figure1_with_goal(tmp_path)
    proc = subprocess.run([str(CLI), str(path), "--property", text, "-q", "-o", "-"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    sol = json.loads(proc.stdout)
    r = apsolve.check(apsolve.load(str(path)), text)
    assert sol["property"] == r.property == text
    assert sol["result"] == r.result
    assert tuple(sol["bounds"]) == r.bounds
    assert r.bounds[0] <= r.result <= r.bounds[1]
    want = {'Pmax=? [ F "goal" ]': 1.0, 'Pmax=? [ F<=5 "goal" ]': 0.0, 'Pmax=? [ F<=6 "goal" ]': 1.0,
            'Rmax=? [ C<=10 ]': 4.0, 'Rmax=? [ LRA ]': 1.0, 'Pmin=? [ F "goal" ]': 0.0}[text]
    assert r.bounds[0] <= want <= r.bounds[1] and r.bounds[1] - r.bounds[0] <= 1e-8
    if "<=" in text:
        assert len(r.step_policy) == int(text.split("<=")[1].split()[0].rstrip("]"))


def test_a_bad_property_is_refused_alike(tmp_path):
    path = figure1_with_goal(tmp_path)
    for text in ['Pmax=? [ F "nope" ]', 'P=? [ F "goal" ]', 'Pmax=? [ F<=x "goal" ]']:
        message = cli_error(path, "--property", text)
        assert message.startswith("property: at column "), message
        with pytest.raises(ValueError) as e:
            apsolve.check(apsolve.load(str(path)), text)
        assert str(e.value) == message
    message = cli_error(path, "--property", 'Pmax=? [ F "goal" ]', "--method", "ap-vi")
    with pytest.raises(ValueError):
        apsolve.solve(apsolve.load(str(path)), method="ap-vi", evaluation="sweeps")
    assert "the ap-vi method answers the discounted objective only" in message
