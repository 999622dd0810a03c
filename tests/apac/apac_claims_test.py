#!/usr/bin/env python3
"""The Figure-5 claims section of tools/apac-experiments.py's report, on synthetic run CSVs
whose verdicts are known: every row's Welch p-value and Holm-adjusted p are recomputed here,
independently (Student's t by Simpson's rule, Holm by its definition over all subsets' orders),
and the verdicts follow from them; a difference that is significant alone (p about 0.01) but
not after the correction for the table's 28 comparisons is undecided; the interquartile mean
and the probability of improvement against hand counts.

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
# Holm by hand: p = (0.01, 0.04, 0.03, 0.005) sorted is 0.005, 0.01, 0.03, 0.04, times 4, 3, 2, 1:
# 0.02, 0.03, 0.06, 0.04 -> running maximum 0.02, 0.03, 0.06, 0.06.
check(apac_claims.holm([0.01, 0.04, 0.03, 0.005]) == [0.03, 0.06, 0.06, 0.02], "holm by hand")
check(apac_claims.holm([0.5, 0.9]) == [1.0, 1.0], "holm caps at 1")
check(apac_claims.iqm([5, 1, 4, 2, 3, 100, -50, 7]) == 3.5, "iqm of 8: the middle 4")
check(apac_claims.iqm([1, 2, 3, 4, 90]) == 3.0, "iqm of 5: the middle 3")
# P(X > Y) + P(X = Y)/2: 1 beats one of (2, 2, 0), 2 ties two and beats one, 3 beats all: 6/9.
check(abs(apac_claims.prob_improvement([1, 2, 3], [2, 2, 0]) - 6 / 9) < 1e-12, "probability of improvement")


def holm_by_hand(ps, alpha=0.05):
    """Which hypotheses Holm rejects, by its definition: walk the p-values in increasing order,
    rejecting while p_(i) < alpha / (m - i)."""
    order = sorted(range(len(ps)), key=lambda i: ps[i])
    rejected = set()
    for rank, i in enumerate(order):
        if ps[i] >= alpha / (len(ps) - rank):
            break
        rejected.add(i)
    return rejected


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
# walker2d's SAC-L-compact sits 6 below AP-AC with the same spread: t = 6 / 2 at 8 degrees of
# freedom, p about 0.017, significant alone, not among 28 comparisons (Holm rejects the i-th
# smallest only below 0.05 / (28 - i); 22 rows have p near 0, which leaves it 0.05 / 6 at best).
finals["walker2d"]["sac-l-compact"] = level(994)
expected = {  # (claim, task) -> verdict on the primary measure
    ("AP-AC on par with sac", "hopper"): "not contradicted",
    ("AP-AC on par with sac-l-compact", "hopper"): "does not hold",
    ("AP-AC outperforms sac", "walker2d"): "does not hold",  # EARLIER: 2000 in the last 3
    ("AP-AC outperforms sac-ap-env", "walker2d"): "holds",
    ("AP-AC outperforms sac-l-compact", "walker2d"): "cannot be decided",
    ("AP-AC outperforms sac", "halfcheetah"): "cannot be decided",
    ("AP-AC outperforms sac-l-compact", "halfcheetah"): "does not hold",
    ("AP-AC outperforms sac-l-compact", "sumo-2x2"): "holds",
    ("SAC's naive projection below SAC in AP-Env", "walker2d"): "does not hold",
    ("SAC's naive projection below SAC in AP-Env", "halfcheetah"): "does not hold",
    ("SAC's naive projection below SAC in AP-Env", "sumo-2x2"): "does not hold",
    ("SAC-L-compact better than SAC-L (high-dimensional actions)", "ant"): "holds",
    ("SAC-L-compact better than SAC-L (high-dimensional actions)", "sumo-2x2"): "does not hold",
}
PAIRS = {"AP-AC on par with ": "ap-ac", "AP-AC outperforms ": "ap-ac"}


def pair(claim):
    """The two methods of a claim row, first minus second."""
    for prefix, first in PAIRS.items():
        if claim.startswith(prefix):
            return first, claim[len(prefix):]
    if claim.startswith("SAC's naive"):
        return "sac-ap-env", "sac"
    return "sac-l-compact", "sac-l"


# The two evaluations before the last, where they differ from the last: the mean of the last 3
# evaluations of walker2d's SAC is (2 * (2000 + d) + (100 + d)) / 3, above AP-AC's 1000 + d.
EARLIER = {("walker2d", "sac"): 2000.0}


def primary(task, method, table=None):
    table = table or finals
    return [(2 * (EARLIER.get((task, method), v - d) + d) + v) / 3
            for v, d in zip(table[task][method], SPREAD)]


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


COLUMNS = 10  # claim, task, difference, CI, Welch p, Holm p, verdict, final, IQM, P(improvement)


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
        if len(cells) == COLUMNS and cells[0] not in ("claim", "task") and not cells[0].startswith("---"):
            rows[(cells[0], cells[1])] = cells[2:]  # difference 0, CI 1, p 2, Holm 3, verdict 4, ...
    return rows, text


def shown_p(cell):
    return 0.0 if cell == "< 0.001" else float(cell)


root = os.path.join(out, "complete")
write_runs(root)
rows, text = report(root)
check(len(rows) == 5 * 4 + 5 + 2 + 1, f"{len(rows)} claim rows")
check("Family: this table's 28 rows" in text, "the family is stated")
for key, verdict in expected.items():
    check(key in rows and rows[key][4].startswith(verdict), f"{key}: {rows.get(key)}, expected {verdict}")
# Every comparison's p by the independent integral, Holm by its definition, and the verdicts
# that follow: rejected rows are decided by the sign of the difference, the others are not.
keys = [k for k in rows if not k[0].startswith("SAC-L relatively worse")]
ps = []
for claim, task in keys:
    a, b = pair(claim)
    ps.append(welch_by_hand(primary(task, a), primary(task, b)))
trend_key = next(k for k in rows if k[0].startswith("SAC-L relatively worse"))
trend_p = shown_p(rows[trend_key][2])
rejected = holm_by_hand(ps + [trend_p])
for i, (claim, task) in enumerate(keys):
    cells = rows[(claim, task)]
    check(abs(shown_p(cells[2]) - (ps[i] if ps[i] >= 0.001 else 0.0)) < 6e-4,
          f"{claim} {task}: Welch p {cells[2]}, by hand {ps[i]}")
    a, b = pair(claim)
    d = sum(primary(task, a)) / 5 - sum(primary(task, b)) / 5
    check(cells[0] == f"{d:.1f}", f"{claim} {task}: difference {cells[0]}, expected {d:.1f}")
    if claim.startswith("AP-AC on par"):
        want = "does not hold" if i in rejected else "not contradicted"
    else:
        want = ("holds" if d > 0 else "does not hold") if i in rejected else "cannot be decided"
    check(cells[4].startswith(want), f"{claim} {task}: {cells[4]}, Holm by hand: {want}")
moderate = rows[("AP-AC outperforms sac-l-compact", "walker2d")]
check(0.01 < shown_p(moderate[2]) < 0.05 and float(moderate[1][1:-1].split(",")[0]) > 0
      and shown_p(moderate[3]) >= 0.05, f"significant alone, not after Holm: {moderate}")
# The second view: levels 1000 and 100 with the same spread give IQM difference 900 and
# probability of improvement 1 with a degenerate interval; equal samples give 0.5.
walker_sac_ap = rows[("AP-AC outperforms sac-ap-env", "walker2d")]
check(walker_sac_ap[6] == "400.0" and walker_sac_ap[7] == "1.00 [1.00, 1.00]", f"second view {walker_sac_ap}")
halfcheetah_sac = rows[("AP-AC outperforms sac", "halfcheetah")]
check(halfcheetah_sac[7].startswith("0.50 ["), f"equal samples: {halfcheetah_sac}")
# The final evaluation is shown, undecided: walker2d's SAC is 900 below AP-AC there.
check(rows[("AP-AC outperforms sac", "walker2d")][5].startswith("900.0 (Welch p"), "final column")
trend = rows[trend_key]
check(trend[0] == "-1.00" and trend[4] == "holds",
      f"trend row {trend}: ranks of (0, -0.2, -0.2, -0.4, -0.8) against (3, 6, 6, 8, 16)")

# An unfinished seed holds back its comparisons and the trend, which stay in the family with
# p = 1; a finished subset of the other tasks is still decided.
root = os.path.join(out, "unfinished")
write_runs(root, unfinished={"ant-sac-l-s4"})
rows, text = report(root)
check(rows[("AP-AC outperforms sac-l", "ant")][4] == "pending (4 of 5 seeds)", "pending row")
check(rows[("AP-AC outperforms sac", "ant")][4].startswith("holds"), "other ant rows decided")
check("Family: this table's 28 rows" in text, "pending rows stay in the family")
trend = [v for k, v in rows.items() if k[0].startswith("SAC-L relatively worse")]
check(trend and trend[0][4] == "pending (4 of 5 tasks complete)", f"trend pending: {trend}")

# Fixed minus paper variant, per changed method, its own family: AP-AC on HalfCheetah (every
# paper value 300 below: holds), every method on SUMO (the same values: undecided), and a SUMO
# method with an unfinished seed (pending). The unchanged HalfCheetah baselines, read from the
# fixed runs in both variants, get no row.
root = os.path.join(out, "variants")
write_runs(root)
paper = {"halfcheetah": {"ap-ac": level(700)}, "sumo-2x2": copy.deepcopy(finals["sumo-2x2"])}
write_runs(root, table=paper, tag="-paper", unfinished={"sumo-2x2-paper-sac-l-s2"})
rows, text = report(root, "fixed,paper", "## The issue-19 fixes")
check(set(rows) == {("halfcheetah", "ap-ac")} | {("sumo-2x2", m) for m in finals["sumo-2x2"]},
      f"variant rows {sorted(rows)}")
check("this table's 6 rows" in text, "the variant table's family")
check(rows[("halfcheetah", "ap-ac")][0] == "300.0" and rows[("halfcheetah", "ap-ac")][4] == "holds",
      f"{rows[('halfcheetah', 'ap-ac')]}")
same = rows[("sumo-2x2", "ap-ac")]
lo, hi = (float(x) for x in same[1][1:-1].split(","))
check(same[0] in ("0.0", "-0.0") and lo < 0 < hi and same[4] == "cannot be decided", f"equal variants {same}")
check(rows[("sumo-2x2", "sac-l")][4] == "pending (4 of 5 seeds)", f"{rows[('sumo-2x2', 'sac-l')]}")

if failures:
    print("apac_claims_test: FAIL:\n  " + "\n  ".join(failures), file=sys.stderr)
    sys.exit(1)
print(f"apac_claims_test: ok ({len(expected)} verdicts, Welch p, Holm, second view, trend, pending, variants)")
