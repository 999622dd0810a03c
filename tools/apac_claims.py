"""The paper's Figure-5 claims (Section 5), decided from the returns of finished runs.

Each claim is decided twice, on two measures of a seed's return: its final evaluation, and the
mean of its last three evaluations (one evaluation of 10 episodes is noisy: a seed's return can
fall by an order of magnitude between two evaluations). A claim the two measures decide
differently is one this budget does not settle.

Each claim is a sign: a 95 % percentile bootstrap interval of a difference of means over seeds
(seeds resampled independently per method: runs of two methods are not paired). The claim
holds when the interval lies on its side of zero, does not hold when it lies on the other
side, and cannot be decided when it contains zero. A comparison waits ("pending") until every
requested seed of both methods has finished, and fewer than MIN_SEEDS seeds decide nothing.
No correction for the number of comparisons is made. A percentile interval from 5 seeds is
too narrow (it resamples the plug-in variance, without Student's heavier tails), so every
decided verdict also carries the two-sided p-value of Welch's t-test on the same values, and
one whose p is 0.05 or more is marked marginal: the bootstrap decides it, the t-test does not.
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


def with_welch(verdict, a, b):
    """A decided verdict with its Welch p-value; marginal where the t-test does not decide."""
    if verdict not in ("holds", "does not hold"):
        return verdict
    p = welch_p(a, b)
    shown = "< 0.001" if p < 0.001 else f"{p:.3f}"
    return f"{verdict}, marginal (Welch p {shown})" if p >= 0.05 else f"{verdict} (Welch p {shown})"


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


def trend_interval(tasks, finals, resamples=10000, seed=23):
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
    return point, rs[int(0.025 * resamples)], rs[int(0.975 * resamples) - 1]


def finished_seeds(finals, task, methods):
    """How many seeds every one of methods has finished on task."""
    return min(len(finals.get(task, {}).get(m, [])) for m in methods)


def complete(finals, task, methods, seeds):
    return finished_seeds(finals, task, methods) == seeds


def decided_cell(a, b, seeds, rule="greater"):
    """One measure's cells of a comparison of a with b: difference, interval, verdict."""
    d, lo, hi = bootstrap_difference(a, b)
    if seeds < MIN_SEEDS:
        v = f"cannot be decided ({seeds} seeds, fewer than {MIN_SEEDS})"
    elif rule == "on par":
        # An equivalence claim: an interval containing zero does not contradict it.
        v = ("not contradicted (no difference detected; equivalence not tested)"
             if lo <= 0 <= hi else with_welch("does not hold", a, b))
    else:
        v = with_welch(sign_verdict(lo, hi, +1), a, b)
    return f" {d:.1f} | [{lo:.1f}, {hi:.1f}] | {v} |"


def variant_report(by_variant, seeds, changes):
    """The fixed variant against the paper variant, per task and per method the paper variant
    changes (changes(task, method)); by_variant: {variant: measures} as for claims_report.
    Returns Markdown, empty unless both variants have runs."""
    if "fixed" not in by_variant or "paper" not in by_variant:
        return ""
    fixed, paper = by_variant["fixed"], by_variant["paper"]
    head = "".join(f" {m}: fixed − paper | 95 % CI | fixed above paper |" for m, _ in fixed)
    lines = ["## The issue-19 fixes: fixed variant minus paper variant", "",
             f"{seeds} seeds per method; the same rules as the claims above "
             "(bootstrap interval, Welch p, marginal).", "",
             "| task | method |" + head, "|---|---|" + "---|---|---|" * len(fixed)]
    for task in (t for t in ACTION_DIMS if t in paper[0][1]):
        for method in (m for m in paper[0][1][task] if changes(task, m)):
            have = min(finished_seeds(v[0][1], task, (method,)) for v in (fixed, paper))
            if have < seeds:
                lines.append(f"| {task} | {method} |"
                             + f" | | pending ({have} of {seeds} seeds) |" * len(fixed))
                continue
            lines.append(f"| {task} | {method} |" + "".join(
                decided_cell(f[1][task][method], p[1][task][method], seeds)
                for f, p in zip(fixed, paper)))
    return "\n".join(lines) + "\n"


def claims_report(measures, seeds, title, trend=True):
    """measures: [(label, {task: {method: [that measure of each finished seed]}})], every
    measure over the same finished runs; seeds: how many each (task, method) must have; trend:
    whether to decide the claim across all five tasks. Returns Markdown."""
    first = measures[0][1]
    tasks = [t for t in ACTION_DIMS if t in first]
    if not tasks:
        return ""
    head = "".join(f" {m}: difference | 95 % CI | verdict |" for m, _ in measures)
    lines = [f"## Figure-5 claims: {title}", "",
             f"{seeds} seeds per method; 95 % bootstrap intervals of the difference of means. "
             "See tools/apac_claims.py for the rules.", "",
             "| claim | task |" + head, "|---|---|" + "---|---|---|" * len(measures)]

    def pending(claim, task, why):
        lines.append(f"| {claim} | {task} |" + f" | | pending ({why}) |" * len(measures))

    def compare(claim, task, a, b, rule):
        if not complete(first, task, (a, b), seeds):
            pending(claim, task, f"{finished_seeds(first, task, (a, b))} of {seeds} seeds")
            return
        lines.append(f"| {claim} | {task} |" + "".join(
            decided_cell(finals[task][a], finals[task][b], seeds, rule) for _, finals in measures))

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
    if not trend:
        return "\n".join(lines) + "\n"
    name = "SAC-L relatively worse as the action dimension grows"
    ready = [t for t in tasks if complete(first, t, ("sac-l", "ap-ac"), seeds)]
    if len(ready) < len(ACTION_DIMS):
        pending(name, "all five", f"{len(ready)} of {len(ACTION_DIMS)} tasks complete")
        return "\n".join(lines) + "\n"
    cells = []
    for _, finals in measures:
        r, lo, hi = trend_interval(ready, finals)
        v = sign_verdict(lo, hi, -1) if seeds >= MIN_SEEDS else f"cannot be decided ({seeds} seeds)"
        cells.append(f" {r:.2f} | [{lo:.2f}, {hi:.2f}] | {v} |")
    lines.append(f"| {name} (Spearman, dimension vs (SAC-L − AP-AC)/abs(AP-AC)) | all five |"
                 + "".join(cells))
    return "\n".join(lines) + "\n"
