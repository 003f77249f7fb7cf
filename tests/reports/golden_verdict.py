#!/usr/bin/python3
"""Independent values for verdict_test.cc (numpy only): Welch's test from summary statistics,
the t quantiles by bisection on a Simpson-integrated Student t density, and the exact
Mann-Whitney tail by enumerating every split of the pooled sample.

Run: /usr/bin/python3 tests/reports/golden_verdict.py
"""
import itertools
import math

import numpy as np


def t_pdf(u, df):
    c = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)
    return np.exp(c - (df + 1) / 2 * np.log1p(u * u / df))


def t_cdf_abs(t, df):
    """P(|T| <= t) by Simpson's rule."""
    u = np.linspace(0.0, abs(t), 200001)
    f = t_pdf(u, df)
    h = u[1] - u[0]
    return 2 * h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())


def t_quantile(level, df):
    """t with P(|T| <= t) = level."""
    lo, hi = 0.0, 100.0
    for _ in range(80):
        mid = (lo + hi) / 2
        if t_cdf_abs(mid, df) < level:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2


def compare(m1, s1, n1, m2, s2, n2):
    v1, v2 = s1 * s1 / n1, s2 * s2 / n2
    se = math.sqrt(v1 + v2)
    df = (v1 + v2) ** 2 / (v1 * v1 / (n1 - 1) + v2 * v2 / (n2 - 1))
    t = (m1 - m2) / se
    p = 1 - t_cdf_abs(t, df)
    q90 = t_quantile(0.90, df)
    q95 = t_quantile(0.95, df)
    d = m1 - m2
    print(f"ours {m1} ± {s1} (n {n1}) vs {m2} ± {s2} (n {n2}): diff {d} se {se!r} df {df!r} "
          f"t {t!r} p {p!r} ci90 [{d - q90 * se!r}, {d + q90 * se!r}] "
          f"ci95 [{d - q95 * se!r}, {d + q95 * se!r}]")


def exact_mw(x, y):
    pooled = list(x) + list(y)
    def u(a, b):
        return sum(1.0 if p > q else (0.5 if p == q else 0.0) for p in a for q in b)
    obs = u(x, y)
    n1 = len(x)
    tail = total = 0
    for idx in itertools.combinations(range(len(pooled)), n1):
        a = [pooled[i] for i in idx]
        b = [pooled[i] for i in range(len(pooled)) if i not in idx]
        total += 1
        tail += u(a, b) >= obs - 1e-12
    print(f"exact MW x={x} y={y}: U {obs} p {tail / total!r} ({tail}/{total})")


compare(0, 50, 5, 1758, 735, 5)
compare(1200, 100, 5, 1197, 175, 5)
compare(3000, 100, 5, 1197, 175, 5)
compare(900, 600, 3, 1197, 175, 5)
print("t quantile 0.975 df 4:", t_quantile(0.95, 4))
print("t quantile 0.975 df 2:", t_quantile(0.95, 2))
exact_mw([5, 6, 7, 8, 9], [1, 2, 3, 4, 10])
exact_mw([5, 6, 7, 8], [1, 2, 3, 4])
exact_mw([5, 6, 7], [1, 2, 3])
exact_mw([1, 2, 2, 3], [2, 0, 1])
