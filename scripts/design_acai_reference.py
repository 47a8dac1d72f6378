#!/usr/bin/env python3
# The independent reference of tests/design_literature.rs: run `python3 scripts/design_acai_reference.py`.
# Independent ACAI (Du et al. 2015) in plain Python: facets of the zonotope from every
# rank-3 triple of columns, support function, min over +-normals.
import math, itertools
kt, kd, R, m, g, wmax = 6.5e-5, 1.7e-6, 0.45, 6.05, 9.80665, 625.0
def det3(a):
    return (a[0][0]*(a[1][1]*a[2][2]-a[1][2]*a[2][1]) - a[0][1]*(a[1][0]*a[2][2]-a[1][2]*a[2][0])
            + a[0][2]*(a[1][0]*a[2][1]-a[1][1]*a[2][0]))
def normal(u, v, w):
    n = []
    for r in range(4):
        rows = [k for k in range(4) if k != r]
        M = [[u[k], v[k], w[k]] for k in rows]
        n.append((-1)**r * det3(M))
    return n
def acai(cols, lo, hi, G):
    best = math.inf
    units = [[x/math.sqrt(sum(y*y for y in c)) for x in c] for c in cols]
    for i, j, k in itertools.combinations(range(len(cols)), 3):
        n = normal(units[i], units[j], units[k])
        L = math.sqrt(sum(x*x for x in n))
        if L < 1e-9: continue
        n = [x/L for x in n]
        for s in (1, -1):
            h = 0.0
            for c, l, u in zip(cols, lo, hi):
                p = s*sum(a*b for a, b in zip(n, c))
                h += max(p*l, p*u)
            best = min(best, h - s*sum(a*b for a, b in zip(n, G)))
    return best
def frame(pattern, angles):
    cols = []
    for ch, phi in zip(pattern, angles):
        s = 1 if ch == 'P' else -1
        x, y = R*math.cos(phi), R*math.sin(phi)
        # r x (0,0,-1) = (-y, x, 0) scaled by kt; drag -s kd (0,0,-1) = (0,0,s kd)
        cols.append([-kt*y, kt*x, s*kd, kt])
    return cols
def report(pattern, angles):
    cols = frame(pattern, angles); n = len(cols)
    G = [0, 0, 0, m*g]
    lo, hi = [0.0]*n, [wmax**2]*n
    out = [acai(cols, lo, hi, G)]
    for i in range(n):
        h2 = hi[:]; h2[i] = 0.0
        out.append(acai(cols, lo, h2, G))
    return out
hexa = [math.radians(a) for a in (30, -30, -90, -150, 150, 90)]
octo = [math.radians(22.5 + 45*i) for i in range(8)]
for p in ("PNPNPN", "PPNNPN"):
    print(p, [round(x, 6) for x in report(p, hexa)])
for p in ("PNPNPNPN", "PPNNPPNN"):
    r = report(p, octo); print(p, round(r[0], 6), round(min(r[1:]), 6))
