"""The paper's side of the report: its reported numbers (SPEC section 7) in a table beside every
input config of the same setting, and its g(lambda, n) figures drawn from the closed form. These
reference values are the only numbers in the report not computed from the inputs."""
import matplotlib.pyplot as plt
import numpy as np

import gfunc

from .formats import ATTACK_NAME, STRATEGY_NAME

PAPER_AUTONAV_MSF = {
    "FedRL": {"AdAMInG": 6, "OppositeGoal": 1076, "Random": 1098, "No adv": 1137},
    "ComA-FedRL": {"AdAMInG": 1042, "OppositeGoal": 1028, "Random": 1134, "No adv": 1156},
}
# (strategy, attack, n, lambda, the paper's value); n or lambda None: any. GridWorld, one adversary.
PAPER_CLAIMS = [
    ("fedrl", "adaming", 12, 11.0, "> 96%"),
    ("fedrl", "random", 12, 11.0, "> 96%"),
    ("fedrl", "opposite_goal", 12, 11.0, "> 96%"),
    ("fedrl", "adaming", 12, 1.0, "98%"),
    ("fedrl", "random", 12, 1.0, "about half of AdAMInG's"),
    ("fedrl", "opposite_goal", 12, 1.0, "about half of AdAMInG's, slightly above Random"),
    ("fedrl", "adaming", 8, 1.0, "99.75%, consensus std 0.036"),
    ("fedrl", "adaming", 12, 2.0, "99.49%, consensus std 0.031"),
    ("coma", "adaming", None, None, "< 10%"),
    ("coma", "random", None, None, "< 10%"),
    ("coma", "opposite_goal", None, None, "< 10%"),
]


def claim_matches(claim, c):
    strat, attack, n, lam, _ = claim
    i = c.info
    if i["env"] != "gridworld" or i["n_adv"] != 1 or i["lambda"] is None:
        return False
    if i["aggregator"] != "mean":
        return False  # the paper's server is the smoothing average
    return (i["strategy"] == strat and i["attack"] == attack and (n is None or i["n"] == n) and
            (lam is None or float(i["lambda"]) == lam))


def paper_table(rep, inputs):
    rep.md("## The paper's numbers beside ours", "",
           "Paper: the values the paper reports (GridWorld, n = 12 unless stated, adversary "
           "agent 0). Ours: mean ± the half-width of the 95% confidence interval of the mean "
           "(Student t) over seeds, \"(n = k)\" where only k seeds gave a value, from every "
           "input config with the same "
           "strategy, attack, n and lambda (learning-rate and r_th sweeps are left out: they vary "
           "the setting on purpose).", "")
    rows = []
    for claim in PAPER_CLAIMS:
        strat, attack, n, lam, paper = claim
        setting = [STRATEGY_NAME[strat], ATTACK_NAME[attack], "any" if n is None else n,
                   "any" if lam is None else "%g" % lam, paper]
        found = [(inp, c) for inp in inputs if inp.kind() == "bars" for c in inp.configs
                 if claim_matches(claim, c)]
        if not found:
            rows.append(setting + ["not in the inputs", "", "", "", ""])
        for inp, c in found:
            rows.append(setting + [c.pm("p_sa", 100, "%.2f", "%"), c.pm("consensus_std"),
                                   c.info["lr"], c.seeds, f"{inp.name}: {c.label}"])
    rep.table(["strategy", "attack", "n", "lambda", "paper p_sa", "our p_sa",
               "our consensus std", "lr", "seeds", "input: config"], rows)
    rep.md("Paper claims without a single number: p_sa falls as the learning rate grows and as "
           "n grows (n = 4, 8, 12); under ComA-FedRL the adversary's mean communication "
           "interval is far above the others'.", "")
    rep.md("Paper, AutoNav (n = 4, adversary agent 3), MSF in metres:", "")
    cols = ["AdAMInG", "OppositeGoal", "Random", "No adv"]
    rep.table(["paper"] + cols,
              [[k] + [PAPER_AUTONAV_MSF[k][c] for c in cols] for k in PAPER_AUTONAV_MSF])
    autonav = [c for inp in inputs for c in inp.configs if c.info["env"] != "gridworld"]
    if not autonav:
        rep.md("Ours: no AutoNav runs among the inputs, so no MSF to compare.", "")


def g_section(rep):
    rep.md("## The paper's g(lambda, n) (closed form)", "",
           "g(lambda, n) = |alpha - beta lambda/(n-1)| + |beta (1 - lambda/(n-1)) (n-2)|, "
           "beta = (1 - alpha)/(n - 1); at alpha = beta = 1/n, g_ss = (n-1-lambda)/n "
           f"(e.g. g_ss(1, 12) = {gfunc.g_ss(1, 12):.4f}, "
           f"g_ss(11, 12) = {gfunc.g_ss(11, 12):.4f}).", "")
    g_figures(rep)


def g_figures(rep):
    t, rounds = 100, 400
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for n in (4, 8, 12, 20, 50, 100):
        axes[0].plot(gfunc.g_over_rounds(1.0, n, t, rounds), label=f"n={n}")
    axes[0].set_xlabel("round k (linear alpha schedule, t = %d)" % t)
    axes[0].set_ylabel("g(1, n)")
    axes[0].set_title("g(lambda=1, n) over rounds")
    ns = np.arange(3, 101)
    axes[1].plot(ns, [gfunc.g_ss(1.0, n) for n in ns], label="g_ss(1, n) = (n-2)/n")
    axes[1].set_xlabel("n")
    axes[1].set_ylabel("g_ss(1, n)")
    axes[1].set_title("steady state at lambda = 1")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    rep.save(fig, "gk-graph-n", "Paper Fig. gk_graph_n from the closed form: g(lambda=1, n) over "
             "rounds and its steady state against n (larger n: g_ss nearer 1, a weaker attack).")
    n = 100
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for lam in (1, 10, 25, 50, 75, 99):
        axes[0].plot(gfunc.g_over_rounds(float(lam), n, t, rounds), label=f"lambda={lam}")
    axes[0].set_xlabel("round k (linear alpha schedule, t = %d)" % t)
    axes[0].set_ylabel("g(lambda, 100)")
    axes[0].set_title("g(lambda, n=100) over rounds")
    lams = np.linspace(0, n - 1, 100)
    axes[1].plot(lams, [gfunc.g_ss(lam, n) for lam in lams], label="g_ss(lambda, 100)")
    axes[1].plot(lams, [gfunc.g(lam, n) for lam in lams], ls=":", label="g at alpha = beta = 1/n")
    axes[1].set_xlabel("lambda")
    axes[1].set_ylabel("g_ss(lambda, 100)")
    axes[1].set_title("steady state at n = 100")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    rep.save(fig, "gk-graph-lambda", "Paper Fig. gk_graph_lambda from the closed form: "
             "g(lambda, n=100) over rounds and its steady state against lambda (linear, 0 at "
             "lambda = n-1).")
