#!/usr/bin/env python3
"""Runs a grid of apac-train runs (task x variant x method x seed) and reports them like Figure 5.

  tools/apac-experiments.py --apac-train build/bin/apac-train --out bench/apac \
      --tasks hopper,walker2d,halfcheetah,ant,sumo-2x2 --seeds 1,2,3,4,5 \
      --steps 100000 --eval-every 10000 --eval-episodes 10 --variants fixed,paper --jobs 2

Runs go --jobs at a time with OMP_NUM_THREADS=1 and, unless set, OPENBLAS_CORETYPE=Haswell and
ATEN_CPU_CAPABILITY=avx2 (the same kernels on every machine with AVX2). A run whose CSV already
ends at --steps is skipped; an unfinished one resumes from its checkpoint (runs/NAME.ckpt,
written after each evaluation, removed when the run ends), so an interrupted grid, called again,
resumes where each run stopped. Variants (VARIANTS below): "fixed" runs every task and method
with the issue-19 fixes; "paper" adds, on --paper-tasks, the earlier variant (relaxed Concrete
actions and density, alpha over every factor) for the methods it changes; "authors" adds, on
--authors-tasks, every method under the authors' settings (docs/apac.md, "Settings"; on
sumo-2x2 their scenario, --sumo-scenario sumo-rl). The
settings can also be set one by one for the whole grid (--start-steps ... --critic). With
--commit, each run that finishes is committed (its CSV, policy and CPU time), and only then;
--nice runs apac-train at that niceness. Then, per task and
variant: a learning-curve PNG (mean over seeds with a shaded standard error; gnuplot), a summary
CSV of those curves, and a Markdown table of final returns (mean +- standard error, per seed,
steps per second of wall time and of CPU time, runs/NAME.cpu) and of AP-AC minus each baseline
with a 95 % bootstrap confidence interval; plus one REPORT.md of all tables, ending with the
paper's Figure-5 claims decided from the finished runs (tools/apac_claims.py) and, with both
variants, each changed method's fixed minus paper return. --report-only
redoes the reports from the CSVs present.
"""
import argparse
import concurrent.futures
import csv
import math
import os
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from apac_claims import K_LAST, bootstrap_difference, claims_report, variant_report  # noqa: E402

COLOURS = {"ap-ac": "#1f4fd1", "sac": "#2ca02c", "sac-ap-env": "#17becf",
           "sac-l": "#d62fc9", "sac-l-compact": "#d62728"}


# name: (run-name suffix, apac-train options, applies(task, method)). The entropy scope only
# changes AP-AC; the discrete policy changes every method on a discrete task.
DISCRETE_TASKS = ("sumo-2x2",)
# The authors' settings where they differ from the project's (docs/apac.md, "Settings"; their
# file and line there): the start steps, initial log alpha and evaluation episodes, which are
# apac-train's defaults now, are given anyway so that the variant does not move with them.
AUTHORS = ["--entropy-scope", "all", "--start-steps", "10000", "--update-after", "1000",
           "--initial-log-alpha", "1", "--std", "softplus", "--time-limit", "terminal",
           "--eval-episodes", "30"]
VARIANTS = {
    "fixed": ("", ["--discrete-policy", "one-hot", "--entropy-scope", "free"],
              lambda task, method: True),
    "paper": ("-paper", ["--discrete-policy", "relaxed", "--entropy-scope", "all"],
              lambda task, method: method == "ap-ac" or task in DISCRETE_TASKS),
    # SAC v1's value network for the baselines (SAC.py, LSAC.py); AP-AC is twin-Q there too;
    # on SUMO their scenario, SUMO-RL's 2x2grid (envs/ap_sumo2x2grid.py).
    "authors": ("-authors", lambda task, method: AUTHORS + ([] if method == "ap-ac" else ["--critic", "sac-v1"])
                + (["--sumo-scenario", "sumo-rl"] if task in DISCRETE_TASKS else []),
                lambda task, method: True),
}
# The grid's settings, passed to every run when given: (option, what it sets).
SETTINGS = [("--start-steps", "uniformly random actions before the policy acts"),
            ("--update-after", "the first gradient step follows this step"),
            ("--initial-log-alpha", "log of the tuned entropy coefficient at the start"),
            ("--std", "exp-clamp or softplus"),
            ("--time-limit", "bootstrap or terminal"),
            ("--critic", "twin-q or sac-v1 (the baselines; AP-AC keeps twin Q)")]


def variant_tasks(args, variant, tasks):
    if variant == "fixed":
        return tasks
    chosen = (args.paper_tasks if variant == "paper" else args.authors_tasks).split(",")
    return [t for t in tasks if t in chosen]


def run_name(task, method, seed, tag):
    base = os.path.splitext(os.path.basename(task))[0]
    return f"{base}{tag}-{method}-s{seed}"


def variant_runs(args, tasks, methods, seeds):
    """(task, method, seed, tag, options) of every run the grid holds."""
    runs = []
    for variant in args.variants.split(","):
        tag, options, applies = VARIANTS[variant]
        runs += [(t, m, s, args.tag + tag, options(t, m) if callable(options) else options)
                 for s in seeds for t in variant_tasks(args, variant, tasks) for m in methods
                 if applies(t, m)]
    return runs


def setting_options(args, method):
    """The grid-wide settings that were given (--critic only for the baselines)."""
    out = []
    for option, _ in SETTINGS:
        value = getattr(args, option[2:].replace("-", "_"))
        if value is not None and not (option == "--critic" and method == "ap-ac"):
            out += [option, str(value)]
    return out


def finished(path, steps):
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
        return bool(rows) and int(rows[-1]["step"]) == steps
    except (OSError, KeyError, ValueError):
        return False


def run_one(args, task, method, seed, tag, options, extra):
    name = run_name(task, method, seed, tag)
    out_csv = os.path.join(args.out, "runs", name + ".csv")
    checkpoint = os.path.join(args.out, "runs", name + ".ckpt")
    if finished(out_csv, args.steps):
        return name, "skipped", 0.0
    resumed = os.path.exists(checkpoint)
    cmd = [args.apac_train, "--task", task, "--algorithm", method, "--seed", str(seed),
           "--steps", str(args.steps), "--eval-every", str(args.eval_every),
           "--eval-episodes", str(args.eval_episodes), "--csv", out_csv, "--quiet",
           "--checkpoint", checkpoint] + setting_options(args, method) + options + extra
    # One thread, and the same BLAS and ATen kernels on every x86-64 machine with AVX2: a run is
    # then reproducible from its seed across machines (OpenBLAS otherwise picks its kernels by
    # CPU model, and a different kernel's rounding sends the run down another trajectory).
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.setdefault("OPENBLAS_CORETYPE", "Haswell")
    env.setdefault("ATEN_CPU_CAPABILITY", "avx2")
    # NAME.cpu: the CPU seconds of the run (its SUMO servers included), summed over its
    # invocations: its cost, where wall time also counts what other processes took. It is taken
    # away while an invocation runs, so a run whose invocation was killed with this script has
    # none (its cost is unknown) instead of a short one.
    cpu_path = os.path.join(args.out, "runs", name + ".cpu")
    before = read_cpu(cpu_path) if resumed else 0.0
    if os.path.exists(cpu_path):
        os.remove(cpu_path)
    start = time.time()
    with open(os.path.join(args.out, "runs", name + ".log"), "a" if resumed else "w") as log:
        rc, cpu = run_child(cmd, log, env, args.nice)
    if before is not None:
        with open(cpu_path + ".tmp", "w") as f:
            f.write(f"{before + cpu:.2f}\n")
        os.replace(cpu_path + ".tmp", cpu_path)
    if rc == 0 and os.path.exists(checkpoint):
        os.remove(checkpoint)  # the CSV holds the finished run; the buffer is large
    status = "ok" if rc == 0 else f"exit {rc}"
    if rc == 0 and args.commit and finished(out_csv, args.steps):
        status += commit_run(args, name, [out_csv, os.path.splitext(out_csv)[0] + ".policy", cpu_path])
    return name, status + (" (resumed)" if resumed else ""), time.time() - start


GIT_LOCK = threading.Lock()


def commit_run(args, name, paths):
    """Commits a finished run's files, and only those (git add FILES; git commit -- FILES)."""
    paths = [os.path.abspath(p) for p in paths if os.path.exists(p)]
    with GIT_LOCK:
        for attempt in range(10):  # another agent may hold the index lock
            add = subprocess.run(["git", "add", "--"] + paths, cwd=args.out, capture_output=True, text=True)
            done = add.returncode == 0 and subprocess.run(
                ["git", "commit", "-q", "-m", f"{os.path.normpath(args.out)}: run {name} finished", "--"] + paths,
                cwd=args.out, capture_output=True, text=True).returncode == 0
            if done:
                return ", committed"
            time.sleep(2 + attempt)
    return ", NOT committed (git failed)"


def run_child(cmd, log, env, niceness=0):
    """Runs cmd to its end; its exit status and the CPU seconds of it and the children it reaped."""
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            preexec_fn=(lambda: os.nice(niceness)) if niceness else None)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, usage.ru_utime + usage.ru_stime


def read_cpu(path):
    try:
        with open(path) as f:
            return float(f.read())
    except (OSError, ValueError):
        return None


def load_curve(path, column="return_mean"):
    with open(path) as f:
        return [(int(r["step"]), float(r[column])) for r in csv.DictReader(f)]


def method_paths(args, task, method, seeds, variant):
    """The run CSVs of a method in a variant; a method the variant does not change is read
    from the fixed runs (never a method it changes: those wait for their own runs)."""
    tag, _, applies = VARIANTS[variant]
    tags = (args.tag + tag,) if applies(task, method) else (args.tag + tag, args.tag)
    for t in tags:
        paths = [os.path.join(args.out, "runs", run_name(task, method, seed, t) + ".csv")
                 for seed in seeds]
        paths = [p for p in paths if os.path.exists(p)]
        if paths:
            return paths
    return []


def mean_curve(runs):
    """(step, mean, s.e.) at the steps every run evaluated."""
    steps = sorted(set.intersection(*[set(s for s, _ in r) for r in runs]))
    return [(step,) + mean_se([dict(r)[step] for r in runs]) for step in steps]


def mean_se(values):
    n = len(values)
    m = sum(values) / n
    if n < 2:
        return m, 0.0
    var = sum((v - m) ** 2 for v in values) / (n - 1)
    return m, math.sqrt(var / n)


def report_task(args, task, methods, seeds, variant):
    base = os.path.splitext(os.path.basename(task))[0] + args.tag + VARIANTS[variant][0]
    curves, train_curves, table, all_finals = {}, {}, [], {}
    done_finals, done_tails = {}, {}
    for method in methods:
        paths = method_paths(args, task, method, seeds, variant)
        if not paths:
            continue
        runs = [load_curve(p) for p in paths]
        rates = [r[-1][0] / max(s, 1e-9) for r, (_, s) in
                 zip(runs, (load_curve(p, "seconds")[-1] for p in paths))]
        done = [(r, p) for r, p in zip(runs, paths) if r[-1][0] == args.steps]
        cpu = [read_cpu(os.path.splitext(p)[0] + ".cpu") for _, p in done]
        cpu_rates = [args.steps / c for c in cpu if c]
        train_runs = [load_curve(p, "train_return") for p in paths]
        curves[method] = mean_curve(runs)
        train_curves[method] = mean_curve(train_runs)
        finals = [r[-1][1] for r in runs]
        all_finals[method] = finals
        done_finals[method] = [r[-1][1] for r, _ in done]
        done_tails[method] = [tail_mean(r) for r, _ in done]
        m, se = mean_se(finals)
        tail_m, tail_se = mean_se([tail_mean(r) for r in runs])
        # The stochastic policy's training episodes, averaged per seed over the second half.
        halves = []
        for c in train_runs:
            late = [v for step, v in c if 2 * step > c[-1][0]]
            halves.append(sum(late) / len(late))
        train_m, train_se = mean_se(halves)
        table.append((method, len(runs), min(r[-1][0] for r in runs), m, se, tail_m, tail_se,
                      finals, train_m, train_se, sum(rates) / len(rates), cpu_rates))
    if not curves:
        return "", {}, {}
    summary = os.path.join(args.out, base + "-curves.csv")
    with open(summary + ".tmp", "w") as f:
        f.write("method,step,return_mean,return_se\n")
        for method, curve in curves.items():
            for step, m, se in curve:
                f.write(f"{method},{step},{m:.4f},{se:.4f}\n")
    os.replace(summary + ".tmp", summary)
    plot_task(args, base, "", curves, f"deterministic evaluation, mean ± s.e. over {len(seeds)} seeds")
    # The stochastic policy's last finished training episode at each evaluation; SAC's is in
    # the environment without persistence, so it is not comparable with the others.
    plot_task(args, base, "-train", train_curves,
              f"last training episode (stochastic policy), mean ± s.e. over {len(seeds)} seeds")
    lines = [f"### {base}", "",
             "| method | seeds | steps | final return (mean ± s.e.) | per seed "
             "| mean of the last 3 evaluations (± s.e.) | training episodes, second half (± s.e.) "
             "| steps/s (wall) | steps per CPU second (finished runs whose CPU time is known) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (method, n, steps, m, se, tail_m, tail_se, finals, train_m, train_se, rate,
         cpu_rates) in sorted(table, key=lambda t: -t[3]):
        per_seed = ", ".join(str(round(v)) for v in finals)  # an int: never "-0"
        per_cpu = f"{sum(cpu_rates) / len(cpu_rates):.0f} ({len(cpu_rates)} runs)" if cpu_rates else "—"
        lines.append(f"| {method} | {n} | {steps} | {m:.1f} ± {se:.1f} | {per_seed} "
                     f"| {tail_m:.1f} ± {tail_se:.1f} | {train_m:.1f} ± {train_se:.1f} | {rate:.0f} "
                     f"| {per_cpu} |")
    if "ap-ac" in all_finals and len(all_finals) > 1:
        lines += ["", "| difference | final return, mean over seeds | 95 % bootstrap CI |", "|---|---|---|"]
        for method, finals in all_finals.items():
            if method != "ap-ac":
                d, lo, hi = bootstrap_difference(all_finals["ap-ac"], finals)
                lines.append(f"| AP-AC − {method} | {d:.2f} | [{lo:.2f}, {hi:.2f}] |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, base + "-final.md"), "w") as f:
        f.write(text)
    return text, done_finals, done_tails


def tail_mean(curve):
    """The claims' primary measure: the mean of a run's last K_LAST evaluations (the last one
    alone is noisy)."""
    return sum(v for _, v in curve[-K_LAST:]) / len(curve[-K_LAST:])


def plot_task(args, base, suffix, curves, title):
    data = os.path.join(args.out, base + suffix + "-plot.dat")
    with open(data, "w") as f:
        for method, curve in curves.items():
            f.write(f'"{method}"\n')
            for step, m, se in curve:
                f.write(f"{step} {m} {m - se} {m + se}\n")
            f.write("\n\n")
    png = os.path.join(args.out, base + suffix + ".png")
    plots = []
    for i, method in enumerate(curves):
        c = COLOURS.get(method, "#444444")
        plots.append(f"'{data}' index {i} using 1:3:4 with filledcurves lc rgb '{c}' "
                     "fs transparent solid 0.2 noborder notitle")
        plots.append(f"'{data}' index {i} using 1:2 with lines lw 2 lc rgb '{c}' title '{method}'")
    script = "\n".join([
        "set terminal pngcairo size 800,560 font ',11'" if has_cairo() else
        "set terminal png size 800,560",
        f"set output '{png}'",
        f"set title '{base}: {title}'",
        "set xlabel 'environment steps'", "set ylabel 'return'", "set key left top",
        "set grid", "plot " + ", \\\n  ".join(plots), ""])
    subprocess.run(["gnuplot"], input=script, text=True, check=True)


def has_cairo():
    out = subprocess.run(["gnuplot", "-e", "set terminal"], capture_output=True, text=True)
    return "pngcairo" in (out.stdout + out.stderr)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--apac-train", default="build/bin/apac-train")
    p.add_argument("--out", default="bench/apac")
    p.add_argument("--tasks", default="hopper")
    p.add_argument("--methods", default="ap-ac,sac,sac-ap-env,sac-l,sac-l-compact")
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--steps", type=int, default=100000)
    p.add_argument("--eval-every", type=int, default=10000)
    p.add_argument("--eval-episodes", type=int, default=30)
    p.add_argument("--variants", default="fixed", help="fixed, paper and/or authors (see VARIANTS)")
    p.add_argument("--paper-tasks", default="halfcheetah,sumo-2x2",
                   help="the tasks the paper variant runs on")
    p.add_argument("--authors-tasks", default="hopper,halfcheetah",
                   help="the tasks the authors variant runs on")
    for option, what in SETTINGS:
        p.add_argument(option, default=None, help=what + " (default: apac-train's)")
    p.add_argument("--nice", type=int, default=0, help="niceness of the apac-train runs")
    p.add_argument("--commit", action="store_true",
                   help="git-commit each run's CSV, policy and CPU time when it finishes")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--tag", default="", help="suffix of the run names (e.g. a persistence study)")
    p.add_argument("--extra", default="", help="more apac-train options, space-separated")
    p.add_argument("--report-only", action="store_true")
    args = p.parse_args()
    tasks = args.tasks.split(",")
    methods = args.methods.split(",")
    seeds = [int(s) for s in args.seeds.split(",")]
    for variant in args.variants.split(","):
        if variant not in VARIANTS:
            print(f"apac-experiments: unknown variant '{variant}' ({', '.join(VARIANTS)})", file=sys.stderr)
            return 2
    os.makedirs(os.path.join(args.out, "runs"), exist_ok=True)
    failed = 0
    if not args.report_only:
        grid = variant_runs(args, tasks, methods, seeds)
        extra = args.extra.split()
        start = time.time()
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = [pool.submit(run_one, args, *run, extra) for run in grid]
            for i, fut in enumerate(concurrent.futures.as_completed(futures), 1):
                name, status, secs = fut.result()
                failed += not status.startswith(("ok", "skipped"))
                print(f"[{i}/{len(grid)}] {name}: {status} ({secs:.0f} s, "
                      f"{time.time() - start:.0f} s elapsed)", flush=True)
    report, by_variant = [], {}
    for v in args.variants.split(","):
        tag = args.tag + VARIANTS[v][0]
        finals, tails = {}, {}
        for t in variant_tasks(args, v, tasks):
            text, done, done_tails = report_task(args, t, methods, seeds, v)
            if text:
                report.append(text)
                name = os.path.splitext(os.path.basename(t))[0]
                finals[name], tails[name] = done, done_tails
        if finals:
            by_variant[v] = (tails, finals)
            report.append(claims_report(tails, len(seeds), f"{v} variant" + (f" ({tag})" if tag else ""),
                                        trend=v == "fixed", final=finals))
    report.append(variant_report(by_variant, len(seeds), VARIANTS["paper"][2]))
    report.append(variant_report(by_variant, len(seeds), VARIANTS["authors"][2], other="authors"))
    with open(os.path.join(args.out, "REPORT" + args.tag + ".md"), "w") as f:
        f.write("\n".join(r for r in report if r))
    print("\n".join(r for r in report if r))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
