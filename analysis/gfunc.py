"""The paper's g(lambda, n): how much of the honest agents' information survives one
AdAMInG round (Sec. AdAMInG, Eq. g and Eq. g_ss). 0 is a perfect attack, 1 a failed one.

    g(lambda, n) = |alpha - beta*lambda/(n-1)| + |beta*(1 - lambda/(n-1))*(n-2)|

with the server's smoothing constants alpha (own weight) and beta = (1 - alpha)/(n - 1).
At the steady state alpha = beta = 1/n this is g_ss = (n - 1 - lambda)/n for lambda <= n-1.
"""


def beta_of(alpha, n):
    """The weight of every other agent when the own weight is alpha (alpha + (n-1) beta = 1)."""
    return (1.0 - alpha) / (n - 1)


def g(lam, n, alpha=None, beta=None):
    """g(lambda, n) for smoothing constants alpha, beta (default: the steady state 1/n)."""
    if alpha is None:
        alpha = 1.0 / n
    if beta is None:
        beta = beta_of(alpha, n)
    return abs(alpha - beta * lam / (n - 1)) + abs(beta * (1.0 - lam / (n - 1)) * (n - 2))


def g_ss(lam, n):
    """The paper's closed-form steady state (Eq. g_ss)."""
    return (n - 1 - lam) / n


def alpha_linear(k, n, t):
    """The engine's default ("linear") alpha schedule: max(1/n, 1 - (1 - 1/n) k / t)."""
    return max(1.0 / n, 1.0 - (1.0 - 1.0 / n) * k / t)


def g_over_rounds(lam, n, t, rounds):
    """g at rounds 0..rounds-1 under the linear schedule with decay length t."""
    return [g(lam, n, alpha_linear(k, n, t)) for k in range(rounds)]


def check(tol=1e-12):
    """Self-check against the closed forms; returns a list of failure messages (empty: pass)."""
    bad = []
    for n in range(3, 21):
        if abs(g(n - 1, n)) > tol:
            bad.append(f"g(n-1, n) = {g(n - 1, n)} != 0 for n = {n}")
        for lam in (0.0, 0.5, 1.0, 2.0, n / 2, n - 1.0):
            if abs(g(lam, n) - g_ss(lam, n)) > tol:
                bad.append(f"g(lambda={lam}, n={n}) = {g(lam, n)} != g_ss = {g_ss(lam, n)}")
            # k = 0: alpha = 1, beta = 0, so g = |1| + 0 = 1 whatever lambda.
            a = alpha_linear(0, n, 100)
            want = abs(1.0 - 0.0) + 0.0
            if a != 1.0 or abs(g(lam, n, a) - want) > tol:
                bad.append(f"g at alpha=1 (k=0) = {g(lam, n, a)} != {want} (n={n}, lambda={lam})")
    if abs(g_ss(1, 12) - 10 / 12) > tol or abs(g(1, 12) - 10 / 12) > tol:
        bad.append(f"g_ss(1, 12) = {g_ss(1, 12)}, g(1, 12) = {g(1, 12)} != 10/12")
    return bad
