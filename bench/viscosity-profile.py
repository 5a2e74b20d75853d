#!/usr/bin/env python3
"""Re-analyse the block profiles of a reverse-Poiseuille viscosity run.

Input: the JSON of `dpd-solver|md-solver viscosity --json` (its `block_u`), or a LAMMPS
`fix ave/chunk` file of bin-averaged vx (bench/lammps/in.rp-*; pass --g, --ly, --block-time).
For each fit window (bins within SKIP of the force-reversal planes left out) it prints nu
from the whole-run profile after DROP time units, the batch-means standard error for
several batch lengths (blocks independent, and inflated for the slowest mode's correlation
as particles/src/viscosity.rs does), the autocorrelation of the block curvatures against
e^{-t/tau}, tau = (L_y / 2 pi)^2 / nu, and the profile's residual to the parabola near the
planes.

With --seeds (several runs of one setup, different seeds): per run nu +- se at each
skip (a JSON run's own blocks; a LAMMPS file's blocks in batches of >= --batch-tau 2.5 tau), then the mean, the seed-to-seed standard deviation and the rms
of the runs' se (these two should agree) and the standard error of the mean.

Usage:
    bench/viscosity-profile.py run.json [--drop 20] [--skips 0,0.5,1,1.5]
    bench/viscosity-profile.py lammps.prof --g 0.2 --ly 12 --block-time 1.0
    bench/viscosity-profile.py --seeds s1.json s2.json s3.json s4.json [--skips 0.5,1]
    bench/viscosity-profile.py --seeds a.prof b.prof --g 0.5 --ly 24 --block-time 1 --drop 10
"""

import argparse
import json
import math
import sys

import numpy as np


def read(args):
    return read_file(args.file, args)


def read_file(path, args):
    """(bin centres, block profiles (blocks, bins), g, L_y, block time) of a JSON or LAMMPS run."""
    if path.endswith(".json"):
        r = json.load(open(path))
        return (np.array(r["profile_y"]), np.array(r["block_u"]), r["g"], r["box_len"][1],
                r["block_time"])
    ys, blocks, cur = None, [], []
    for line in open(path):
        if line.startswith("#"):
            continue
        f = line.split()
        if len(f) == 3:
            if cur:
                blocks.append(cur)
            cur = []
            continue
        cur.append((float(f[1]), float(f[3])))
    if cur:
        blocks.append(cur)
    ys = np.array([c[0] for c in blocks[0]])
    u = np.array([[c[1] for c in b] for b in blocks])
    return ys, u, args.g, args.ly, args.block_time


def kappa(y, u, ly, skip):
    """Mean curvature (c2_upper - c2_lower) / 2 of the two halves' parabolas; u is (n, bins)."""
    half = ly / 2
    d = np.where(y < half, np.minimum(y, half - y), np.minimum(y - half, ly - y))
    out = []
    for lo in (True, False):
        m = (d + 1e-9 >= skip) & ((y < half) == lo)
        yy = y[m] - y[m].mean()
        a = np.vstack([np.ones_like(yy), yy, yy * yy]).T
        c = np.linalg.lstsq(a, u[:, m].T, rcond=None)[0]
        out.append(c[2])
    return 0.5 * (out[1] - out[0])


def inflation(x):
    e = 1 - math.exp(-x)
    rho = e * e / (2 * x * (1 - e / x))
    return 1 + 2 * rho / e, rho


def seeds(files, skips, args):
    """Per run nu +- se at each skip, then the seed table. JSON runs: their own blocks. LAMMPS
    files (--g --ly --block-time): DROP time units dropped, the blocks grouped into batches of
    at least BATCH_TAU relaxation times (the run's own nu at that skip)."""
    for skip in skips:
        nus, ses, halves = [], [], []
        for f in files:
            try:
                y, u, g, ly, bt = read_file(f, args)
            except (OSError, ValueError, KeyError, IndexError) as e:
                print(f"  {f}: skipped ({e})")
                continue
            extra = ""
            if f.endswith(".json"):
                r = json.load(open(f))
                extra = f"T {r['temperature']:.4f}, {r['wall_s']:.0f} s, "
            else:
                u = u[int(round(args.drop / bt)):]
            k = kappa(y, u, ly, skip)
            nu = g / (2 * k.mean())
            h = len(k) // 2
            halves.append((g / (2 * k[:h].mean()), g / (2 * k[h:].mean())))
            m = 1
            if not f.endswith(".json"):
                tau = (ly / (2 * math.pi)) ** 2 / nu
                m = max(1, math.ceil(args.batch_tau * tau / bt - 1e-9))
                nb = len(k) // m
                k = k[len(k) - nb * m:].reshape(nb, m).mean(axis=1)
            se = nu * k.std(ddof=1) / math.sqrt(len(k)) / k.mean()
            nus.append(nu)
            ses.append(se)
            print(f"  skip {skip} {f}: nu = {nu:.4f} +- {se:.4f} ({extra}{len(k)} batches of "
                  f"{m * bt:g} tu)")
        nus, ses = np.array(nus), np.array(ses)
        sd, rms = nus.std(ddof=1), math.sqrt((ses ** 2).mean())
        print(f"skip {skip}: mean {nus.mean():.4f} +- {sd / math.sqrt(len(nus)):.4f} (scatter), "
              f"+- {rms / math.sqrt(len(nus)):.4f} (claimed); seed-to-seed sd {sd:.4f}, rms se "
              f"{rms:.4f}, ratio {sd / rms:.2f} ({len(nus)} runs)")
        h = np.array(halves)
        dh = h[:, 0] - h[:, 1]
        print(f"  halves in time: first {h[:, 0].mean():.4f}, second {h[:, 1].mean():.4f}, "
              f"difference {dh.mean():+.4f} +- {dh.std(ddof=1) / math.sqrt(len(dh)):.4f}")


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--seeds":
        ap = argparse.ArgumentParser()
        ap.add_argument("--seeds", nargs="+")
        ap.add_argument("--skips", default="0.5,1")
        ap.add_argument("--g", type=float, help="LAMMPS files: the body force")
        ap.add_argument("--ly", type=float, help="LAMMPS files: L_y")
        ap.add_argument("--block-time", type=float, help="LAMMPS files: time units per block")
        ap.add_argument("--drop", type=float, default=0.0,
                        help="LAMMPS files: time units dropped at the start")
        ap.add_argument("--batch-tau", type=float, default=2.5,
                        help="LAMMPS files: batches of at least this many relaxation times")
        a = ap.parse_args()
        seeds(a.seeds, [float(x) for x in a.skips.split(",")], a)
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--g", type=float)
    ap.add_argument("--ly", type=float)
    ap.add_argument("--block-time", type=float)
    ap.add_argument("--drop", type=float, default=0.0, help="time units dropped at the start")
    ap.add_argument("--skips", default="0,0.5,1,1.5")
    args = ap.parse_args()
    y, u, g, ly, bt = read(args)
    nd = int(round(args.drop / bt))
    u = u[nd:]
    n = len(u)
    print(f"{args.file}: {n} blocks of {bt} time units after dropping {nd}; g = {g}, L_y = {ly}")
    for skip in [float(s) for s in args.skips.split(",")]:
        k = kappa(y, u, ly, skip)
        kall = kappa(y, u.mean(axis=0, keepdims=True), ly, skip)[0]
        nu = g / (2 * kall)
        tau = (ly / (2 * math.pi)) ** 2 / nu
        print(f"\nskip {skip}: nu = {nu:.4f}; tau = {tau:.2f}; halves in time "
              f"{g / (2 * k[: n // 2].mean()):.4f} {g / (2 * k[n // 2:].mean()):.4f}")
        kc = k - k.mean()
        ac = [np.dot(kc[: n - l], kc[l:]) / np.dot(kc, kc) for l in range(0, min(n, int(3 * tau / bt) + 2))]
        print("  autocorrelation of block kappa at lag t: " + " ".join(
            f"{l * bt:.1f}:{a:+.2f}(e^-t/tau {math.exp(-l * bt / tau):.2f})" for l, a in enumerate(ac)
            if l % max(1, int(round(tau / bt / 3))) == 0))
        for m in [1, 2, 4, 8, 16, 32, 64]:
            nb = n // m
            if nb < 4:
                break
            kb = k[: nb * m].reshape(nb, m).mean(axis=1)
            se = kb.std(ddof=1) / math.sqrt(nb)
            x = m * bt / tau
            f, rho = inflation(x)
            r1 = np.dot(kb[:-1] - kb.mean(), kb[1:] - kb.mean()) / np.dot(kb - kb.mean(), kb - kb.mean())
            print(f"  batches of {m * bt:6.1f} ({x:5.2f} tau) x {nb:4d}: se(nu) = "
                  f"{nu * se / kall:.4f} naive, {nu * se / kall * math.sqrt(f):.4f} inflated "
                  f"(x{math.sqrt(f):.2f}); lag-1 {r1:+.2f} (model {rho:.2f})")
        # residual of the whole-run profile to the window parabola, per bin
        half = ly / 2
        um = u.mean(axis=0)
        res = []
        for lo in (True, False):
            sel = (y < half) == lo
            d = np.where(y < half, np.minimum(y, half - y), np.minimum(y - half, ly - y))
            m = (d + 1e-9 >= skip) & sel
            c = np.polyfit(y[m], um[m], 2)
            res.append((um - np.polyval(c, y))[sel])
        r = 0.5 * (res[0] - res[1])
        print("  residual to the fitted parabola (mean of halves, sign of the lower): " +
              " ".join(f"{v:+.4f}" for v in r))


if __name__ == "__main__":
    main()
