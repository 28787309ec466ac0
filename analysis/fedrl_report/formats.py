"""How the report shows numbers, names and file names: percentages, large and non-finite values,
the paper's names of strategies and attacks, series labels and figure-name slugs."""
import math

STRATEGY_NAME = {"fedrl": "FedRL", "coma": "ComA-FedRL"}
ATTACK_NAME = {"adaming": "AdAMInG", "random": "Random", "opposite_goal": "OppositeGoal",
               "none": "no adversary"}


def pct(v):
    return "n/a" if v is None else "%.2f%%" % (100 * v)


def num(v, fmt):
    if not math.isfinite(v):
        return "n/a"  # not a number fedrl writes (it writes null): never "nan" or "inf"
    return "%.3g" % v if abs(v) >= 1e4 else fmt % v


def opt_num(v, fmt, unit=""):
    return "n/a" if v is None else num(v, fmt) + unit


def short_key(k):
    return k.split(".")[-1]


def slug(s):
    return "".join(ch if ch.isalnum() else "-" for ch in s).strip("-").lower()


def attack_label(attack):
    """The paper's name of an attack (fedrl's own for the attacks the paper does not have)."""
    return ATTACK_NAME.get(attack, attack)


def strategy_name(c):
    return STRATEGY_NAME.get(c.info["strategy"], c.info["strategy"])


def attack_name(c):
    a = attack_label(c.info["attack"])
    if c.info["n_adv"] > 1:
        a = f"{c.info['n_adv']}x {a}"
    return a


def series_label(c, drop_keys):
    """The config's label without the tokens of the given swept keys."""
    drop = tuple(short_key(k) + "=" for k in drop_keys)
    toks = [t for t in c.label.split(" ") if not t.startswith(drop)]
    return " ".join(toks) or c.label
