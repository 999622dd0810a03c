"""The paper's Figure-5 claims (Section 5), decided from the returns of finished runs.

The primary measure, fixed before the runs were read: a seed's mean over its last K_LAST (3)
evaluations (one evaluation of 10 episodes is noisy: a seed's return can fall by an order of
magnitude between two). The final evaluation alone is shown beside it, undecided.

Each claim is one comparison of two methods' means over seeds (runs of two methods are not
paired): its p-value is the two-sided p of Welch's t-test, and the family is every row of the
table (every comparison and the trend claim; a pending row or one with too few seeds counts
with p = 1, so the family does not shrink while runs are missing). Holm's step-down
correction keeps the family-wise error at ALPHA (0.05): a row is decided when its Holm-adjusted
p is below ALPHA, in the direction of the difference of means (the claim holds, or does not
hold); otherwise it cannot be decided. An "on par" claim cannot be confirmed this way: it does
not hold when the adjusted p is below ALPHA, and is otherwise not contradicted. The trend
claim's p is its bootstrap's: twice the smaller share of resampled correlations on either side
of zero. The 95 % percentile bootstrap interval of each difference is shown, as before.

A second view (Agarwal et al., "Deep RL at the edge of the statistical precipice", NeurIPS
2021), on the same primary measure and deciding nothing: the difference of the interquartile
means across seeds (the mean of the middle half, scipy's trim_mean(x, 0.25)), and the
probability of improvement P(X > Y) + P(X = Y) / 2 of a seed of the first method over a seed of
the second, with a 95 % percentile bootstrap interval (seeds resampled per method).

A comparison waits ("pending") until every requested seed of both methods has finished, and
fewer than MIN_SEEDS seeds decide nothing.
"""
import math
import random

# Action dimensions as the paper lists them for the trend claim (Section 5).
ACTION_DIMS = {"hopper": 3, "walker2d": 6, "halfcheetah": 6, "ant": 8, "sumo-2x2": 16}
BASELINES = ("sac", "sac-ap-env", "sac-l", "sac-l-compact")
# "better than SAC-L in high-dimensional action tasks": the two with the most action dimensions.
HIGH_DIMENSIONAL = ("ant", "sumo-2x2")
ON_PAR_TASKS = ("hopper",)  # "except for Hopper where AP-AC and baselines are on par"
# Fewer seeds than this decide nothing: the interval of one or two seeds is degenerate.
MIN_SEEDS = 3
K_LAST = 3     # the primary measure: the mean of each seed's last K_LAST evaluations
ALPHA = 0.05   # family-wise error rate of each table


def mean(xs):
    return sum(xs) / len(xs)


def bootstrap_difference(a, b, resamples=10000, seed=19):
    """Mean of a minus mean of b and its 95 % percentile bootstrap interval."""
    rng = random.Random(seed)
    diffs = sorted(mean(rng.choices(a, k=len(a))) - mean(rng.choices(b, k=len(b)))
                   for _ in range(resamples))
    return mean(a) - mean(b), diffs[int(0.025 * resamples)], diffs[int(0.975 * resamples) - 1]


def incomplete_beta(x, a, b):
    """Regularised incomplete beta I_x(a, b), by its continued fraction (modified Lentz)."""
    if x <= 0.0 or x >= 1.0:
        return 0.0 if x <= 0.0 else 1.0
    if x > (a + 1.0) / (a + b + 2.0):  # the fraction converges fast only below this point
        return 1.0 - incomplete_beta(1.0 - x, b, a)
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                     + a * math.log(x) + b * math.log1p(-x)) / a
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    f = d
    for m in range(1, 500):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            f *= c * d
        if abs(c * d - 1.0) < 1e-15:
            break
    return front * f


def welch_p(a, b):
    """Two-sided p-value of Welch's t-test of mean(a) = mean(b)."""
    def var(xs):
        m = mean(xs)
        return sum((x - m) ** 2 for x in xs) / (len(xs) - 1)
    va, vb = var(a) / len(a), var(b) / len(b)
    d = mean(a) - mean(b)
    if va + vb == 0.0:
        return 1.0 if d == 0.0 else 0.0
    t = d / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return incomplete_beta(df / (df + t * t), df / 2.0, 0.5)


def sign_verdict(lo, hi, side):
    """side +1: the claim says the difference is positive; -1: negative."""
    if side * lo > 0 and side * hi > 0:
        return "holds"
    if side * lo < 0 and side * hi < 0:
        return "does not hold"
    return "cannot be decided"


def ranks(xs):
    """Ranks from 1, ties sharing their average rank."""
    order = sorted(range(len(xs)), key=lambda i: xs[i])
    r = [0.0] * len(xs)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and xs[order[j + 1]] == xs[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return r


def spearman(xs, ys):
    rx, ry = ranks(xs), ranks(ys)
    mx, my = mean(rx), mean(ry)
    sxy = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    sxx = sum((a - mx) ** 2 for a in rx)
    syy = sum((b - my) ** 2 for b in ry)
    return sxy / (sxx * syy) ** 0.5 if sxx > 0 and syy > 0 else 0.0


def relative_gap(sac_l, ap_ac):
    return (mean(sac_l) - mean(ap_ac)) / abs(mean(ap_ac))


def trend_interval(tasks, finals, resamples=10000, seed=23, keep=False):
    """Spearman correlation of action dimension with SAC-L's gap to AP-AC relative to AP-AC's
    mean, and its bootstrap interval (seeds resampled within each task and method)."""
    dims = [ACTION_DIMS[t] for t in tasks]
    point = spearman(dims, [relative_gap(finals[t]["sac-l"], finals[t]["ap-ac"]) for t in tasks])
    rng = random.Random(seed)
    rs = []
    for _ in range(resamples):
        gaps = []
        for t in tasks:
            a, b = finals[t]["sac-l"], finals[t]["ap-ac"]
            gaps.append(relative_gap(rng.choices(a, k=len(a)), rng.choices(b, k=len(b))))
        rs.append(spearman(dims, gaps))
    rs.sort()
    out = (point, rs[int(0.025 * resamples)], rs[int(0.975 * resamples) - 1])
    return out + (rs,) if keep else out


def finished_seeds(finals, task, methods):
    """How many seeds every one of methods has finished on task."""
    return min(len(finals.get(task, {}).get(m, [])) for m in methods)


def complete(finals, task, methods, seeds):
    return finished_seeds(finals, task, methods) == seeds


def holm(pvalues):
    """Holm's step-down adjusted p-values, in the given order: the i-th smallest p becomes
    max over j <= i of min(1, (m - j + 1) p_(j))."""
    m = len(pvalues)
    order = sorted(range(m), key=lambda i: pvalues[i])
    adjusted, running = [1.0] * m, 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * pvalues[i]))
        adjusted[i] = running
    return adjusted


def iqm(xs):
    """The interquartile mean: the mean after cutting int(n / 4) values from each end."""
    ys = sorted(xs)
    cut = len(ys) // 4
    return mean(ys[cut:len(ys) - cut])


def prob_improvement(a, b):
    """P(X > Y) + P(X = Y) / 2 for X a value of a and Y one of b (the Mann-Whitney U / (n m))."""
    return sum((x > y) + 0.5 * (x == y) for x in a for y in b) / (len(a) * len(b))


def prob_improvement_interval(a, b, resamples=2000, seed=29):
    rng = random.Random(seed)
    ps = sorted(prob_improvement(rng.choices(a, k=len(a)), rng.choices(b, k=len(b)))
                for _ in range(resamples))
    return ps[int(0.025 * resamples)], ps[int(0.975 * resamples) - 1]


def fmt_p(p):
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


class Row:
    """One comparison of a table: first minus second, the claim's direction or on par."""

    def __init__(self, cells, rule="greater", primary=None, final=None, why=None):
        self.cells, self.rule, self.primary, self.final, self.why = cells, rule, primary, final, why
        self.p, self.shown, self.too_few = 1.0, None, False

    def prepare(self, seeds):
        if self.why is None and seeds < MIN_SEEDS:
            self.why = f"{seeds} seeds, fewer than {MIN_SEEDS}"
            self.too_few = True
        if self.primary is not None and self.shown is None:
            a, b = self.primary
            self.d, self.lo, self.hi = bootstrap_difference(a, b)
            if self.why is None:
                self.p = welch_p(a, b)

    def verdict(self, adjusted):
        if self.why is not None:
            return (f"cannot be decided ({self.why})" if self.too_few
                    else f"pending ({self.why})")
        sign = 1 if self.d > 0 else -1 if self.d < 0 else 0
        if self.rule == "on par":
            return ("does not hold" if adjusted < ALPHA else
                    "not contradicted (no difference detected; equivalence not tested)")
        side = -1 if self.rule == "less" else 1
        if adjusted >= ALPHA or sign == 0:
            return "cannot be decided"
        return "holds" if sign == side else "does not hold"

    def line(self, adjusted):
        v = self.verdict(adjusted)
        if self.primary is None or (self.why is not None and not self.too_few):
            return f"| {' | '.join(self.cells)} | | | | | {v} | | | |"
        if self.shown is not None:  # the trend row: its own numbers, no second view
            d, lo, hi, final = self.shown
            second = " — | — |"
        else:
            d, lo, hi = self.d, self.lo, self.hi
            a, b = self.primary
            plo, phi = prob_improvement_interval(a, b)
            fa, fb = self.final
            final = f"{mean(fa) - mean(fb):.1f} (Welch p {fmt_p(welch_p(fa, fb))})"
            second = f" {iqm(a) - iqm(b):.1f} | {prob_improvement(a, b):.2f} [{plo:.2f}, {phi:.2f}] |"
        p = "" if self.too_few else fmt_p(self.p)
        q = "" if self.too_few else fmt_p(adjusted)
        return (f"| {' | '.join(self.cells)} | {d:.{self.digits}f} | [{lo:.{self.digits}f}, "
                f"{hi:.{self.digits}f}] | {p} | {q} | {v} | {final} |" + second)

    digits = 1


def table_lines(rows, seeds, first_header):
    """The rows under one Holm correction, the family being all of them."""
    for r in rows:
        r.prepare(seeds)
    adjusted = holm([r.p for r in rows])
    head = (f"| {first_header} | difference, mean of the last {K_LAST} evaluations | 95 % bootstrap CI "
            "| Welch p | Holm p | verdict | final evaluation: difference (Welch p) "
            "| IQM difference | P(first > second) [95 % CI] |")
    cols = first_header.count("|") + 1
    lines = [head, "|" + "---|" * (cols + 8)]
    lines += [r.line(q) for r, q in zip(rows, adjusted)]
    return lines


VARIANT_TITLES = {
    "paper": ("The issue-19 fixes: fixed variant minus paper variant", "fixed above paper"),
    "authors": ("The authors' settings: fixed variant minus authors variant",
                "fixed above authors"),
}


def variant_report(by_variant, seeds, changes, other="paper"):
    """The fixed variant against another (paper or authors), per task and per method the other
    variant changes (changes(task, method)); by_variant: {variant: (primary, final)}, each
    {task: {method: [values of the finished seeds]}}. Returns Markdown, empty unless both
    variants have runs."""
    if "fixed" not in by_variant or other not in by_variant:
        return ""
    (fixed, fixed_final), (paper, paper_final) = by_variant["fixed"], by_variant[other]
    rows = []
    for task in (t for t in ACTION_DIMS if t in paper):
        for method in (m for m in paper[task] if changes(task, m)):
            have = min(finished_seeds(v, task, (method,)) for v in (fixed, paper))
            if have < seeds:
                rows.append(Row([task, method], why=f"{have} of {seeds} seeds"))
                continue
            rows.append(Row([task, method], primary=(fixed[task][method], paper[task][method]),
                            final=(fixed_final[task][method], paper_final[task][method])))
    title, claim = VARIANT_TITLES[other]
    lines = [f"## {title}", "",
             f"{seeds} seeds per method; the rules of the claims above, the family being this "
             f"table's {len(rows)} rows (Holm, family-wise error {ALPHA}); the claim is "
             f"\"{claim}\".", ""] + table_lines(rows, seeds, "task | method")
    return "\n".join(lines) + "\n"


def trend_p(tasks, values, resamples=10000, seed=23):
    point, lo, hi, rs = trend_interval(tasks, values, resamples, seed, keep=True)
    below = sum(r <= 0 for r in rs) / len(rs)
    above = sum(r >= 0 for r in rs) / len(rs)
    return point, lo, hi, min(1.0, 2 * min(below, above))


def claims_report(primary, seeds, title, trend=True, final=None):
    """primary (and final, the final evaluations; default: primary): {task: {method: [that
    measure of each finished seed]}}, over the same finished runs; seeds: how many each (task,
    method) must have; trend: whether to decide the claim across all five tasks. Returns
    Markdown."""
    final = final if final is not None else primary
    tasks = [t for t in ACTION_DIMS if t in primary]
    if not tasks:
        return ""
    rows = []

    def compare(claim, task, a, b, rule):
        if not complete(primary, task, (a, b), seeds):
            rows.append(Row([claim, task], why=f"{finished_seeds(primary, task, (a, b))} of {seeds} seeds"))
            return
        rows.append(Row([claim, task], rule, (primary[task][a], primary[task][b]),
                        (final[task][a], final[task][b])))

    for t in tasks:
        for b in BASELINES:
            if t in ON_PAR_TASKS:
                compare(f"AP-AC on par with {b}", t, "ap-ac", b, "on par")
            else:
                compare(f"AP-AC outperforms {b}", t, "ap-ac", b, "greater")
    for t in tasks:
        compare("SAC's naive projection below SAC in AP-Env", t, "sac-ap-env", "sac", "greater")
    for t in tasks:
        if t in HIGH_DIMENSIONAL:
            compare("SAC-L-compact better than SAC-L (high-dimensional actions)", t,
                    "sac-l-compact", "sac-l", "greater")
    if trend:
        name = ("SAC-L relatively worse as the action dimension grows (Spearman, dimension vs "
                "(SAC-L − AP-AC)/abs(AP-AC))")
        ready = [t for t in tasks if complete(primary, t, ("sac-l", "ap-ac"), seeds)]
        if len(ready) < len(ACTION_DIMS):
            rows.append(Row([name, "all five"], why=f"{len(ready)} of {len(ACTION_DIMS)} tasks complete"))
        else:
            r, lo, hi, p = trend_p(ready, primary)
            fr = trend_interval(ready, final)[0]
            row = Row([name, "all five"], "less", primary=([], []))
            row.shown = (r, lo, hi, f"{fr:.2f}")
            row.d, row.lo, row.hi, row.digits = r, lo, hi, 2
            if seeds >= MIN_SEEDS:
                row.p = p
            rows.append(row)
    lines = [f"## Figure-5 claims: {title}", "",
             f"{seeds} seeds per method. Primary measure: each seed's mean of its last {K_LAST} "
             f"evaluations. Family: this table's {len(rows)} rows, Holm's correction at "
             f"family-wise error {ALPHA} (a pending row counts with p = 1). The interquartile "
             "mean and the probability of improvement are a second view and decide nothing. "
             "See tools/apac_claims.py for the rules.", ""] + table_lines(rows, seeds, "claim | task")
    return "\n".join(lines) + "\n"
