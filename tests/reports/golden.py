#!/usr/bin/python3
"""Independent reference values for reports_tests (numpy only; scipy is not available).

Run: /usr/bin/python3 tests/reports/golden.py. The printed constants are pasted into
statistics_test.cc and builder_test.cc. Quantiles use numpy's default (linear); the two-sided
Welch p-value integrates the Student t density numerically (Simpson's rule), independently of the
incomplete-beta code under test.
"""
import math

import numpy as np


def t_pdf(u, df):
    c = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)
    return np.exp(c - (df + 1) / 2 * np.log1p(u * u / df))


def welch(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    vx, vy = x.var(ddof=1) / len(x), y.var(ddof=1) / len(y)
    t = (x.mean() - y.mean()) / math.sqrt(vx + vy)
    df = (vx + vy) ** 2 / (vx ** 2 / (len(x) - 1) + vy ** 2 / (len(y) - 1))
    # p = 1 - 2 * integral_0^|t| pdf, Simpson with 200001 points
    u = np.linspace(0.0, abs(t), 200001)
    f = t_pdf(u, df)
    h = u[1] - u[0]
    integral = h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())
    return t, df, 1.0 - 2.0 * integral


def trim_mean(a, p):
    a = np.sort(np.asarray(a, float))
    k = int(math.floor(p * len(a)))
    return a[k:len(a) - k].mean()


def mwu(x, y):
    return np.mean([[1.0 if a > b else (0.5 if a == b else 0.0) for b in y] for a in x])


def show(name, v):
    print(f"{name} = {v:.15g}")


# statistics_test.cc
x = [1.2, 2.3, 3.1, 4.8, 5.0]
y = [2.0, 2.9, 3.5, 4.1, 6.2, 7.7]
t, df, p = welch(x, y)
show("welch_t", t)
show("welch_df", df)
show("welch_p", p)
z = [3.0, -1.0, 7.5, 2.0, 2.0, 10.0, 4.0]
show("z_q10", np.quantile(z, 0.10))
show("z_q25", np.quantile(z, 0.25))
show("z_q90", np.quantile(z, 0.90))
show("z_std", np.std(z, ddof=1))
show("z_iqm", trim_mean(z, 0.25))

# builder_test.cc: the fixed ReportData
final = {
    ("Hopper", "QWR-LSE"): [1500, 1900, 1620],
    ("Hopper", "QWR-MAX"): [1700, 1400, 1650],
    ("Hopper", "AWR"): [100, 160, 90],
    ("Hopper", "Random"): [20, 30],
    ("Walker2d", "QWR-LSE"): [1200, 1350, 990],
    ("Walker2d", "QWR-MAX"): [1000, 1400, 1100],
    ("Walker2d", "AWR"): [60, 75, 40],
    ("Walker2d", "Random"): [5, 15],
}
for (env, label), s in final.items():
    s = np.asarray(s, float)
    sd = s.std(ddof=1) if len(s) > 1 else float("nan")
    print(f"{env} {label}: mean={s.mean():.15g} std={sd:.15g} median={np.median(s):.15g} "
          f"q25={np.quantile(s, .25):.15g} q75={np.quantile(s, .75):.15g}")
reference = {"Hopper": 1758.0, "Walker2d": 1301.0}  # best 100K values of Table 1
random = {env: np.mean(final[(env, "Random")]) for env in reference}
norm = {l: {e: (np.asarray(final[(e, l)], float) - random[e]) / (reference[e] - random[e])
            for e in reference} for l in ["QWR-LSE", "QWR-MAX", "AWR"]}
for l, per in norm.items():
    pooled = np.concatenate([per["Hopper"], per["Walker2d"]])
    means = [per["Hopper"].mean(), per["Walker2d"].mean()]
    show(f"{l} IQM", trim_mean(pooled, 0.25))
    show(f"{l} median", np.median(means))
    show(f"{l} mean", np.mean(means))
    show(f"{l} optimality_gap", 1.0 - np.minimum(pooled, 1.0).mean())
show("PoI QWR-LSE > QWR-MAX",
     np.mean([mwu(norm["QWR-LSE"][e], norm["QWR-MAX"][e]) for e in reference]))
t, df, p = welch(final[("Hopper", "QWR-LSE")], final[("Hopper", "QWR-MAX")])
show("Hopper QWR-LSE vs QWR-MAX welch_t", t)
show("Hopper QWR-LSE vs QWR-MAX welch_df", df)
show("Hopper QWR-LSE vs QWR-MAX welch_p", p)
