#!/usr/bin/python3
"""Independent reference values for load_test.cc (numpy only).

The fixed database of load_test.cc: per (env, label) three seeds, each with evaluations at
1000, 2000 and 3000 env steps (budget 3000). A run's score at step S is the mean return of its
last evaluation at or before S. The failed run (QWR-LSE, Ring, seed 3) is not in the statistics.
Run: /usr/bin/python3 tests/reports/golden_load.py and paste the printed rows into load_test.cc.
Quantiles use numpy's default (linear); std uses ddof=1.
"""
import numpy as np

# (env, label) -> one list of returns at steps 1000, 2000, 3000 per seed
CURVES = {
    ("Ring", "QWR-LSE"): [[1.0, 4.0, 9.5], [2.0, 5.5, 12.25], [0.5, 3.0, 7.0]],
    ("Maze", "QWR-LSE"): [[10, 20, 31], [12, 18, 27.5], [9, 25, 40]],
    ("Ring", "A&W<R>"): [[1, 2, 3.5], [0.5, 1.5, 2.0], [2, 2.5, 6.0]],
    ("Maze", "A&W<R>"): [[5, 6, 8], [4, 7, 11], [6, 6.5, 7.25]],
    ("Ring", "Random"): [[0.2, 0.3, 0.25], [0.1, 0.4, 0.5], [0.3, 0.2, 0.35]],
    ("Maze", "Random"): [[1, 2, 1.5], [2, 1, 2.5], [0.5, 1.5, 1.0]],
}
STEPS = [1000, 2000, 3000]

for at in (3000, 2000):
    index = STEPS.index(at)
    for (env, label), seeds in CURVES.items():
        s = np.array([curve[index] for curve in seeds], float)
        q25, q75 = np.quantile(s, [0.25, 0.75])
        print(f'      {{{at}, "{env}", "{label}", {s.mean():.15g}, {s.std(ddof=1):.15g}, '
              f'{np.median(s):.15g}, {q25:.15g}, {q75:.15g}}},')
