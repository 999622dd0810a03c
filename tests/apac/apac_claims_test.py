#!/usr/bin/env python3
"""The Figure-5 claims section of tools/apac-experiments.py's report, on synthetic run CSVs
built so that each verdict follows from the data by an argument that needs no bootstrap:
every value of one method above every value of the other makes every resampled difference
positive; two methods with the same values give an interval symmetric around zero.

  apac_claims_test.py SOURCE_DIR OUT_DIR
"""
import copy
import math
import os
import shutil
import subprocess
import sys

src, out = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, "tools"))
import apac_claims  # noqa: E402

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


# The helpers, on hand-computed cases.
check(apac_claims.ranks([6, 3, 6, 8]) == [2.5, 1.0, 2.5, 4.0], "ranks with ties")
check(abs(apac_claims.spearman([3, 6, 6, 8, 16], [5, 4, 4, 2, 1]) + 1.0) < 1e-12, "spearman -1")
check(abs(apac_claims.spearman([1, 2, 3], [1, 3, 2]) - 0.5) < 1e-12, "spearman 0.5")
check(apac_claims.sign_verdict(1, 2, +1) == "holds", "holds")
check(apac_claims.sign_verdict(-2, -1, +1) == "does not hold", "does not hold")
check(apac_claims.sign_verdict(-1, 1, +1) == "cannot be decided", "undecided")
check(apac_claims.sign_verdict(-2, -1, -1) == "holds", "negative side")



def t_two_sided(t, df, n=20000):
    """P(|T| > t) for Student's t by Simpson's rule over [0, t]: independent of the tool's
    continued fraction."""
    c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)
    f = [c * (1 + (t * k / n) ** 2 / df) ** (-(df + 1) / 2) for k in range(n + 1)]
    area = (t / n / 3) * (f[0] + f[-1] + 4 * sum(f[1:-1:2]) + 2 * sum(f[2:-1:2]))
    return 1 - 2 * area


def welch_by_hand(a, b):
    ma, mb = sum(a) / len(a), sum(b) / len(b)
    va = sum((x - ma) ** 2 for x in a) / (len(a) - 1) / len(a)
    vb = sum((x - mb) ** 2 for x in b) / (len(b) - 1) / len(b)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return t_two_sided(abs(ma - mb) / math.sqrt(va + vb), df)


# Welch's p-value: Student's tables (t = 2.776445 is the 0.975 quantile at 4 degrees of
# freedom, 1 the Cauchy quartile) and, at fractional degrees of freedom, the integral.
check(abs(apac_claims.welch_p([1, 3], [1, 3]) - 1.0) < 1e-12, "welch equal samples")
check(apac_claims.welch_p([2, 2, 2], [1, 1, 1]) == 0.0, "welch zero variance")
# a = d ± 1 against b = ±1: each squared standard error is 1, so t = d/sqrt(2) and df = 2, where
# P(|T_2| > t) = 1 - t/sqrt(2 + t^2) = 1 - d/sqrt(4 + d^2).
for d in (0.5, 2.0, 4.3027):
    p = apac_claims.welch_p([d + 1, d - 1], [1.0, -1.0])
    check(abs(p - (1 - d / math.sqrt(4 + d * d))) < 1e-10, f"welch df 2 at t {d}: {p}")
check(abs(apac_claims.incomplete_beta(4 / (4 + 2.776445 ** 2), 2.0, 0.5) - 0.05) < 1e-6, "t table, df 4")
check(abs(apac_claims.incomplete_beta(0.5, 0.5, 0.5) - 0.5) < 1e-12, "Cauchy quartile")
SUMO_AP_AC = [309.07, 379.17, 299.02, 288.81, 292.43]  # a spread seed: bootstrap decides, t does not
SUMO_AP_ENV = [355.51, 353.19, 358.64, 354.87, 347.60]
for a, b in ((SUMO_AP_AC, SUMO_AP_ENV), ([1, 2, 3, 4, 9], [0, 0.5, 1]), ([5, 7, 6, 30], [1, 2, 3, 2, 1])):
    p, q = apac_claims.welch_p(a, b), welch_by_hand(a, b)
    check(abs(p - q) < 1e-7, f"welch p {p} against the integral {q}")
check(apac_claims.with_welch("cannot be decided", [1, 2], [3, 4]) == "cannot be decided", "undecided unmarked")
check(apac_claims.with_welch("holds", [10, 11, 12], [1, 2, 3]) == "holds (Welch p < 0.001)", "decided marked")

SPREAD = [-4.0, -2.0, 0.0, 2.0, 4.0]  # five seeds around a level


def level(x):
    return [x + d for d in SPREAD]


# Final returns per task and method. AP-AC's level is 1000 on every task; SAC-L's relative gap
# (SAC-L - AP-AC) / AP-AC falls with the action dimension (0, -0.2, -0.2, -0.4, -0.8).
finals = {
    "hopper": {"ap-ac": level(1000), "sac": level(1000), "sac-ap-env": level(1000),
               "sac-l": level(1000), "sac-l-compact": level(500)},
    "walker2d": {"ap-ac": level(1000), "sac": level(100), "sac-ap-env": level(600),
                 "sac-l": level(800), "sac-l-compact": level(700)},
    "halfcheetah": {"ap-ac": level(1000), "sac": level(1000), "sac-ap-env": level(300),
                    "sac-l": level(800), "sac-l-compact": level(1500)},
    "ant": {"ap-ac": level(1000), "sac": level(200), "sac-ap-env": level(500),
            "sac-l": level(600), "sac-l-compact": level(900)},
    "sumo-2x2": {"ap-ac": level(1000), "sac": level(100), "sac-ap-env": level(50),
                 "sac-l": level(200), "sac-l-compact": level(150)},
}
expected = {  # (claim, task) -> verdict
    ("AP-AC on par with sac", "hopper"): "not contradicted",
    ("AP-AC on par with sac-l-compact", "hopper"): "does not hold",
    ("AP-AC outperforms sac", "walker2d"): "holds",
    ("AP-AC outperforms sac", "halfcheetah"): "cannot be decided",
    ("AP-AC outperforms sac-l-compact", "halfcheetah"): "does not hold",
    ("AP-AC outperforms sac-l-compact", "sumo-2x2"): "holds",
    ("SAC's naive projection below SAC in AP-Env", "walker2d"): "holds",
    ("SAC's naive projection below SAC in AP-Env", "halfcheetah"): "does not hold",
    ("SAC's naive projection below SAC in AP-Env", "sumo-2x2"): "does not hold",
    ("SAC-L-compact better than SAC-L (high-dimensional actions)", "ant"): "holds",
    ("SAC-L-compact better than SAC-L (high-dimensional actions)", "sumo-2x2"): "does not hold",
}


# The two evaluations before the last, where they differ from the last: the mean of the last 3
# evaluations of walker2d's SAC is (2 * (2000 + d) + (100 + d)) / 3, above AP-AC's 1000 + d.
EARLIER = {("walker2d", "sac"): 2000.0}


def write_runs(root, steps=900, unfinished=(), table=finals, tag=""):
    if not tag:
        shutil.rmtree(root, ignore_errors=True)
        os.makedirs(os.path.join(root, "runs"))
    for task, methods in table.items():
        for method, values in methods.items():
            for seed, v in enumerate(values, 1):
                name = f"{task}{tag}-{method}-s{seed}"
                e = EARLIER.get((task, method), v - SPREAD[seed - 1]) + SPREAD[seed - 1]
                with open(os.path.join(root, "runs", name + ".csv"), "w") as f:
                    f.write("step,return_mean,train_return,seconds\n")
                    f.write(f"{steps // 3},{e},{e},1.0\n")
                    f.write(f"{2 * steps // 3},{e},{e},2.0\n")
                    if name not in unfinished:
                        f.write(f"{steps},{v},{v},3.0\n")


def report(root, variants="fixed", section="## Figure-5 claims"):
    cmd = [sys.executable, os.path.join(src, "tools", "apac-experiments.py"), "--out", root,
           "--tasks", ",".join(finals), "--seeds", "1,2,3,4,5", "--steps", "900", "--report-only",
           "--variants", variants]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(root, "REPORT.md")) as f:
        text = f.read()
    rows = {}
    for line in text[text.index(section):].splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 8 and cells[0] not in ("claim", "task", "---"):
            rows[(cells[0], cells[1])] = cells[2:]  # final: 0-2, last 3: 3-5
    return rows


root = os.path.join(out, "complete")
write_runs(root)
rows = report(root)
check(len(rows) == 5 * 4 + 5 + 2 + 1, f"{len(rows)} claim rows")
tail_expected = dict(expected)
tail_expected[("AP-AC outperforms sac", "walker2d")] = "does not hold"
tail_expected[("SAC's naive projection below SAC in AP-Env", "walker2d")] = "does not hold"
for key, verdict in expected.items():
    check(key in rows and rows[key][2].startswith(verdict), f"{key}: {rows.get(key)}, expected {verdict}")
    check(key in rows and rows[key][5].startswith(tail_expected[key]),
          f"{key} (last 3): {rows.get(key)}, expected {tail_expected[key]}")
# The difference columns are the differences of the means; only EARLIER's rows differ.
d = sum(finals["walker2d"]["ap-ac"]) / 5 - sum(finals["walker2d"]["sac"]) / 5
walker_sac = rows[("AP-AC outperforms sac", "walker2d")]
check(walker_sac[0] == f"{d:.1f}", "difference of means")
check(walker_sac[3] == f"{1000 - (2 * 2000 + 100) / 3:.1f}", f"last-3 difference {walker_sac[3]}")
differ = {k for k, v in rows.items() if v[0] != v[3] or v[1] != v[4]}
check(differ == {("AP-AC outperforms sac", "walker2d"),
                 ("SAC's naive projection below SAC in AP-Env", "walker2d")}, f"rows that differ: {differ}")
trend = [v for k, v in rows.items() if k[0].startswith("SAC-L relatively worse")]
check(len(trend) == 1 and trend[0][0] == "-1.00" and trend[0][2] == "holds" and trend[0][5] == "holds",
      f"trend row {trend}: ranks of (0, -0.2, -0.2, -0.4, -0.8) against (3, 6, 6, 8, 16)")

check(rows[("AP-AC outperforms sac", "walker2d")][2] == "holds (Welch p < 0.001)", "Welch p shown")
check(rows[("AP-AC outperforms sac", "halfcheetah")][2] == "cannot be decided", "undecided unmarked")

# A verdict the bootstrap decides and Welch's t-test does not is marked marginal, with its p.
root = os.path.join(out, "marginal")
spread = copy.deepcopy(finals)
spread["sumo-2x2"]["ap-ac"], spread["sumo-2x2"]["sac-ap-env"] = SUMO_AP_AC, SUMO_AP_ENV
write_runs(root, table=spread)
rows = report(root)
p = welch_by_hand(SUMO_AP_AC, SUMO_AP_ENV)
marginal = rows[("AP-AC outperforms sac-ap-env", "sumo-2x2")]
check(0.05 < p < 0.1 and marginal[1].startswith("[-") and marginal[1].endswith("]")
      and float(marginal[1][1:-1].split(",")[1]) < 0
      and marginal[2] == f"does not hold, marginal (Welch p {p:.3f})", f"marginal row {marginal}, p {p}")

# An unfinished seed holds back its comparisons and the trend; a finished subset of the other
# tasks is still decided.
root = os.path.join(out, "unfinished")
write_runs(root, unfinished={"ant-sac-l-s4"})
rows = report(root)
check(rows[("AP-AC outperforms sac-l", "ant")][2] == "pending (4 of 5 seeds)"
      and rows[("AP-AC outperforms sac-l", "ant")][5] == "pending (4 of 5 seeds)", "pending row")
check(rows[("AP-AC outperforms sac", "ant")][2].startswith("holds"), "other ant rows decided")
trend = [v for k, v in rows.items() if k[0].startswith("SAC-L relatively worse")]
check(trend and trend[0][2] == "pending (4 of 5 tasks complete)", f"trend pending: {trend}")

# Fixed minus paper variant, per changed method: AP-AC on HalfCheetah (every paper value below
# every fixed one: holds), every method on SUMO (the same values: an interval containing
# zero), and a SUMO method with an unfinished seed (pending). The unchanged HalfCheetah
# baselines, read from the fixed runs in both variants, get no row.
root = os.path.join(out, "variants")
write_runs(root)
paper = {"halfcheetah": {"ap-ac": level(700)}, "sumo-2x2": copy.deepcopy(finals["sumo-2x2"])}
write_runs(root, table=paper, tag="-paper", unfinished={"sumo-2x2-paper-sac-l-s2"})
rows = report(root, "fixed,paper", "## The issue-19 fixes")
check(set(rows) == {("halfcheetah", "ap-ac")} | {("sumo-2x2", m) for m in finals["sumo-2x2"]},
      f"variant rows {sorted(rows)}")
check(rows[("halfcheetah", "ap-ac")][:3] == ["300.0", rows[("halfcheetah", "ap-ac")][1],
                                             "holds (Welch p < 0.001)"], f"{rows[('halfcheetah', 'ap-ac')]}")
same = rows[("sumo-2x2", "ap-ac")]
lo, hi = (float(x) for x in same[1][1:-1].split(","))
check(same[0] in ("0.0", "-0.0") and lo < 0 < hi and same[2] == "cannot be decided", f"equal variants {same}")
check(rows[("sumo-2x2", "sac-l")][2] == "pending (4 of 5 seeds)", f"{rows[('sumo-2x2', 'sac-l')]}")

if failures:
    print("apac_claims_test: FAIL:\n  " + "\n  ".join(failures), file=sys.stderr)
    sys.exit(1)
print(f"apac_claims_test: ok ({len(expected)} verdicts, Welch p, marginal, trend, pending, variants)")
