"""A portfolio rebalanced at two frequencies, built from numpy arrays and solved with apsolve.

Two assets, each in a market regime (bear, flat, bull) that changes as a Markov chain, plus a
drawdown bucket. The action is an allocation level 0..2 per asset: the stock may be
rebalanced every step, the property only every c steps. For each c the script solves the
persistent problem with AP-PI, runs the naive and stationary baselines of Section 3, and
draws the objective against c (examples/persistence_portfolio.png).

Run: PYTHONPATH=build/python /usr/bin/python3 examples/persistence_portfolio.py
"""
import itertools
import pathlib
import sys

import numpy as np

import apsolve

REGIMES = 3            # 0 bear, 1 flat, 2 bull
LEVELS = 3             # allocation 0, 1, 2 units per asset
DRAWDOWN = 4           # 0 at the high-water mark ... 3 deep
MEAN = np.array([[-1.5, 0.2, 1.2],    # stock: % per step in each regime
                 [-0.6, 0.3, 0.8]])   # property
VOL = np.array([2.0, 0.8])            # % per step
STAY = np.array([0.85, 0.95])         # probability that an asset's regime stays
RISK, DRAWDOWN_PENALTY, DISCOUNT = 0.05, 0.4, 0.95


def arrays():
    """P (A, S, S) and R (S, A); state (r_stock, r_property, drawdown), action (l_stock, l_prop)."""
    states = list(itertools.product(range(REGIMES), range(REGIMES), range(DRAWDOWN)))
    actions = list(itertools.product(range(LEVELS), range(LEVELS)))
    index = {s: i for i, s in enumerate(states)}
    S, A = len(states), len(actions)

    def regime_step(k, r):
        p = np.full(REGIMES, (1 - STAY[k]) / (REGIMES - 1))
        p[r] = STAY[k]
        return p

    P = np.zeros((A, S, S))
    R = np.zeros((S, A))
    for (r1, r2, d), (l1, l2) in itertools.product(states, actions):
        s, a = index[(r1, r2, d)], actions.index((l1, l2))
        mean = l1 * MEAN[0, r1] + l2 * MEAN[1, r2]
        risk = (l1 * VOL[0]) ** 2 + (l2 * VOL[1]) ** 2
        R[s, a] = mean - RISK * risk - DRAWDOWN_PENALTY * d
        # Drawdown moves with the exposure: down when the mean return is negative.
        exposure = min(1.0, np.sqrt(risk) / 4)
        up = exposure * (0.5 - 0.4 * np.tanh(mean))   # deeper
        down = exposure * (0.5 + 0.4 * np.tanh(mean))  # recovery
        moves = {max(d - 1, 0): down, min(d + 1, DRAWDOWN - 1): up}
        moves[d] = moves.get(d, 0) + max(0.0, 1 - up - down)  # up + down <= 1
        p1, p2 = regime_step(0, r1), regime_step(1, r2)
        for n1, n2 in itertools.product(range(REGIMES), range(REGIMES)):
            for nd, pd in moves.items():
                P[a, s, index[(n1, n2, nd)]] += p1[n1] * p2[n2] * pd
    initial = np.zeros(S)
    initial[[index[(1, 1, 0)]]] = 1.0
    return P, R, initial


def main(out=pathlib.Path(__file__).with_suffix(".png")):
    P, R, initial = arrays()
    persistences = [1, 2, 3, 4, 6, 8, 12]
    methods = ["ap-pi", "stationary", "naive"]
    objective = {m: [] for m in methods}
    print(f"{'c':>3} " + " ".join(f"{m:>12}" for m in methods))
    for c in persistences:
        model = apsolve.model(P, R, DISCOUNT, initial=initial,
                              factors=[("stock", LEVELS, 1), ("property", LEVELS, c)],
                              name=f"portfolio-c{c}")
        for m in methods:
            objective[m].append(apsolve.solve(model, method=m).objective)
        print(f"{c:>3} " + " ".join(f"{objective[m][-1]:>12.4f}" for m in methods))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, gap) = plt.subplots(1, 2, figsize=(10, 4.0))
    styles = {"ap-pi": ("o-", "AP-PI (optimal L-periodic)"),
              "stationary": ("s--", "best stationary policy, persisted"),
              "naive": ("^:", "naive: c = 1 optimum, persisted")}
    best = np.array(objective["ap-pi"])
    for m in methods:
        ax.plot(persistences, objective[m], styles[m][0], label=styles[m][1])
        gap.plot(persistences, 100 * (best - np.array(objective[m])) / np.abs(best), styles[m][0],
                 label=styles[m][1])
    ax.set_ylabel("objective (expected discounted return)")
    ax.set_title("Value against persistence")
    gap.set_ylabel("loss against AP-PI (%)")
    gap.set_title("What the persisted shortcuts lose")
    for a in (ax, gap):
        a.set_xlabel("property rebalancing period c (stock: every step)")
        a.set_xticks(persistences)
        a.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*(pathlib.Path(a) for a in sys.argv[1:2]))
