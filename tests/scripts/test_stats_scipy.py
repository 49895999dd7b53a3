#!/usr/bin/python3
"""amflow's paired tests against SciPy (an independent implementation).

usage: test_stats_scipy.py STATS_REFERENCE_EXE

Feeds fixed data sets (small and large, with and without ties and zero
differences, 0/1 outcomes) to the stats_reference executable and compares
its paired t-test, Wilcoxon signed-rank test and exact McNemar test with
scipy.stats.ttest_rel, scipy.stats.wilcoxon and scipy.stats.binomtest.
Exits 77 (skipped) where SciPy is not installed (python3-scipy).
"""
import json
import math
import random
import subprocess
import sys
import warnings

try:
    from scipy import stats
except ImportError:
    print("SciPy not installed (apt-get install python3-scipy): skipped")
    sys.exit(77)


def datasets():
    rng = random.Random(7)
    out = []
    for n in (3, 5, 8, 12, 20, 50, 51, 80):  # exact Wilcoxon up to 50 differences
        a = [rng.gauss(1.0, 0.3) for _ in range(n)]
        b = [x + rng.gauss(0.15, 0.25) for x in a]
        out.append(("gauss%d" % n, a, b))
    # Ties and zeros among the differences: the normal approximation.
    a = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
    b = [2, 3, 3, 6, 4, 8, 9, 8, 12, 11, 14, 15]
    out.append(("ties_zeros", a, b))
    a = [0.5, 0.25, 0.75, 1.0, 0.5, 0.5, 0.25, 0.125, 2.0, 1.0]
    b = [x + d for x, d in zip(a, [0.25, -0.25, 0.5, 0.25, 0.5, 0.75, 0.25, -0.5, 1.0, 0.5])]
    out.append(("ties_only", a, b))
    out.append(("tiny", [1.0, 2.0], [1.5, 2.25]))
    # 0/1 outcomes on paired seeds.
    for n, pa, pb in ((10, 0.8, 0.4), (20, 0.5, 0.6), (40, 0.9, 0.6), (7, 0.5, 0.5)):
        a = [1.0 if rng.random() < pa else 0.0 for _ in range(n)]
        b = [1.0 if rng.random() < pb else 0.0 for _ in range(n)]
        out.append(("binary%d" % n, a, b))
    return out


def close(x, y, tol=1e-9):
    return x is not None and y is not None and abs(x - y) <= tol * max(1.0, abs(y))


def main():
    warnings.simplefilter("ignore")  # SciPy on small samples and n/a cases
    sets = datasets()
    text = "".join("%s %s %s\n" % (name, ",".join(repr(float(x)) for x in a),
                                   ",".join(repr(float(x)) for x in b)) for name, a, b in sets)
    res = subprocess.run([sys.argv[1]], input=text, capture_output=True, text=True, check=True)
    got = [json.loads(l) for l in res.stdout.splitlines()]
    assert len(got) == len(sets), res.stdout
    bad = []
    checked = 0

    def check(name, what, mine, ref, tol=1e-9):
        nonlocal checked
        checked += 1
        ok = close(mine, ref, tol)
        print("%-12s %-12s amflow %-22r scipy %-22r %s" % (name, what, mine, ref, "ok" if ok else "MISMATCH"))
        if not ok:
            bad.append((name, what))

    z = stats.norm.ppf(0.975) + stats.norm.ppf(0.8)
    for (name, a, b), g in zip(sets, got):
        d = [y - x for x, y in zip(a, b)]
        if len(set(d)) > 1:
            t = stats.ttest_rel(b, a)
            check(name, "t", g["t"], float(t.statistic))
            check(name, "t p", g["t_p"], float(t.pvalue))
            m = sum(d) / len(d)
            sd = math.sqrt(sum((x - m) ** 2 for x in d) / (len(d) - 1))
            if m == 0:
                checked += 1
                if g["power_t"] is not None:
                    bad.append((name, "n for 80% (zero difference: n/a)"))
            else:
                check(name, "n for 80%", g["power_t"],
                       float(math.ceil((z * sd / m) ** 2 + stats.norm.ppf(0.975) ** 2 / 2)))
        if any(x != 0 for x in d):
            mode = "exact" if g["w_exact"] else "approx"
            w = stats.wilcoxon(b, a, zero_method="wilcox", correction=not g["w_exact"], mode=mode)
            check(name, "W " + mode, g["w_statistic"], float(w.statistic))
            check(name, "W p", g["w_p"], float(w.pvalue))
        if "mcnemar_p" in g:
            nb = sum(1 for x, y in zip(a, b) if x == 1 and y == 0)
            nc = sum(1 for x, y in zip(a, b) if x == 0 and y == 1)
            assert (g["mcnemar_b"], g["mcnemar_c"]) == (nb, nc), (name, g)
            ref = 1.0 if nb + nc == 0 else stats.binomtest(min(nb, nc), nb + nc, 0.5).pvalue
            check(name, "McNemar p", g["mcnemar_p"], float(ref))
    print("%d comparisons, %d mismatches" % (checked, len(bad)))
    return 1 if bad or checked < 40 else 0


if __name__ == "__main__":
    sys.exit(main())
