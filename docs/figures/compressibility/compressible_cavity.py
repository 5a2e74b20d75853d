"""Steady 2-D lid-driven cavity of an isothermal compressible Newtonian fluid, Re = 50.

Solves, in units of L, V and rho0 (mu = 1/Re, c_T = 1/Ma_T):

    d rho/dt + div(rho u) = 0
    d(rho u)/dt + div(rho u u) = -grad p + mu lap u + (zeta + mu/3) grad(div u)
    p = c_T^2 (rho - rho0)                      (linear isothermal equation of state)

in the unit square, no-slip walls, lid u = 1 at y = 1 moving in +x. Staggered (MAC) grid, N x N
cells: rho (and p) at the cell centres, the momenta m_x = rho u, m_y = rho v at the faces (rho
at a face is the mean of its two cells), second-order central differences in conservative
form, so the total mass is kept to round-off. The lid speed enters through the ghost row of
u above the lid (u_ghost = 2 u_lid - u), so it is applied on the top wall faces and the two
lid-corner nodes belong to the side walls (u = 0 there). Explicit SSP-RK3 time stepping,
dt = 0.9 / (lambda_acoustic / sqrt(3) + lambda_viscous / 2.51) with lambda_acoustic =
(c_T + 1) 2 sqrt(2) / h and lambda_viscous = 8 (4/3 mu + zeta) / (rho_min h^2), from rest (lid
switched on smoothly over t = 1 L/V) or from a stored field, until the change per unit time
(L/V) of u, v (in V) and of Cp = p / (rho0 V^2) is below --tol = 1e-7 at every point.

Upstream lid corner (--delta-up D): with the singular corner at (0, L), the linear equation of
state and Ma_T = 0.83 the corner cell empties (rho -> 0, dt -> 0; the incompressible Cp there is
about -2.6 on 64^2, below -1/Ma_T^2 = -1.45). The prediction runs therefore let the lid speed
rise from 0 at x = 0 to V at x = D (smoothstep), D = 0.1 L, in every run of a comparison
(baseline included); the downstream corner (L, L), the one the comparison is about, is the
usual singular corner. `n*_d0` runs (D = 0) measure what the ramp changes.

--layered MA_LOW: position-dependent sound speed, Ma_T for y >= 0.7 L (the MD layer of the
triple-decker cases) and MA_LOW below (p = c_T(y)^2 (rho - rho0), row by row of cells).

--eos md / --mu md (`solve`; default linear / const, the behaviour above): the MD Table 2
fluid's measured equation of state and viscosity from md_table2_eos_visc.csv (md-solver eos /
viscosity; the commands are in its header), p = p0 + c_T^2 rho0 g(rho/rho0) with g'(1) = 1
(Ma_T stays defined at rho0) and mu = mu0 h(rho/rho0) with h(1) = 1; g: cubic fit to P(n), h:
quadratic fit to n nu(n), both continued linearly outside the measured densities. With mu(rho)
the viscous term is div tau, tau = mu (grad u + grad u^T - 2/3 div u I) + zeta div u I (equal
to the default form to round-off for constant mu). --eos-shift K:S, --nu-shift N:S move the
fitted EOS shape by S sigma along its principal axis K, or nu(N) by S errors.

Commands (from this folder; PY is a python3 with numpy, and matplotlib for the figure):

    $PY compressible_cavity.py all --work /tmp/compressible-cavity
        # every run of jobs() not yet in WORK (two at a time, each from the Ma_T = 0.05
        # baseline of its grid), then compressible.csv, compressible.png here and the tables
        # of compressible-report.md (printed and in WORK/summary.md)
    $PY compressible_cavity.py figures --work /tmp/compressible-cavity   # outputs only
    $PY compressible_cavity.py solve --n 128 --ma 0.416 --zeta 0 --delta-up 0.1 --out r.npz
    $PY compressible_cavity.py constitutive --work /tmp/compressible-cavity
        # Ma_T = 0.416 with the measured EOS and/or mu(rho) (64^2: the four variants and the
        # error shifts; 128^2: both), one run at a time, each from the stored Ma_T = 0.05
        # baseline (run `all` first, or at least its two baselines), then constitutive.csv,
        # constitutive.png here and WORK/constitutive.md (the tables of the report's section)

Run time (2 shared cores, niced, beside particle runs): the 15 stored runs
took 1896 s of solver wall time in all (64^2: 31-226 s each; 128^2 Ma_T = 0.05 baseline 799 s,
128^2 Ma_T = 0.416 182 s), about 20 min elapsed two at a time; `figures` takes 1.4 s.
Per-run times, steps and dt: the runs table of compressible-report.md / WORK/summary.md.
"""
import argparse
import csv
import json
import os
import sys
import time

import numpy as np

RE = 50.0
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, '..', '..', '..'))
REF = os.path.join(ROOT, 'reference', 'cavity-corner', 're50')
V_REF = 1.08          # lid speed of the reference files (L = 50)
L_REF = 50.0
Y_LAYER = 0.7         # bottom of the MD layer in the triple-decker cases


def smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def lid_profile(x, delta_up, delta_down=0.0):
    """Lid speed along the lid: 1, going smoothly to 0 over delta_up at the upstream corner
    x = 0 and over delta_down at the downstream corner x = 1 (0: no ramp, the usual
    singular corner)."""
    f = np.ones_like(x)
    if delta_up > 0:
        f = f * smoothstep(x / delta_up)
    if delta_down > 0:
        f = f * smoothstep((1.0 - x) / delta_down)
    return f



# ---------------------------------------------------------------- constitutive models
# The MD Table 2 fluid's measured equation of state and viscosity (md_table2_eos_visc.csv
# here, made by the md-solver commands in its header), as
#     p = p0 + c_T^2 rho0 g(rho/rho0),  g(1) = 0, g'(1) = 1   (--eos md; linear: g = r - 1)
#     mu = mu0 h(rho/rho0),             h(1) = 1             (--mu md; constant: h = 1)
# g and h are low-order polynomials in r - 1 fitted to the measurements (weighted least
# squares), used on the measured range of r and continued linearly (C1) outside it.

TABLE = os.path.join(HERE, 'md_table2_eos_visc.csv')
N0 = 0.6              # the Table 2 fluid's number density (rho0)
EOS_ORDER = 3         # P(n): cubic in n/n0 - 1
MU_ORDER = 2          # mu(n) = n nu(n): quadratic in n/n0 - 1


class PolyC1:
    """f(r) = sum_k c[k] (r - 1)^k on [lo, hi], continued linearly (C1) outside."""

    def __init__(self, coef, lo, hi):
        self.coef, self.lo, self.hi = [float(c) for c in coef], float(lo), float(hi)
        self.p = np.polynomial.Polynomial(self.coef)
        self.dp = self.p.deriv()

    def __call__(self, r):
        rc = np.clip(r, self.lo, self.hi)
        return self.p(rc - 1.0) + self.dp(rc - 1.0) * (r - rc)

    def deriv(self, r):
        return self.dp(np.clip(r, self.lo, self.hi) - 1.0)

    def inverse(self, y):
        """r with f(r) = y (f increasing), by interpolation on r in [0.2, 4]."""
        rs = np.linspace(0.2, 4.0, 4001)
        return np.interp(y, self(rs), rs)

    def to_dict(self):
        return dict(coef=self.coef, lo=self.lo, hi=self.hi)

    @staticmethod
    def from_dict(d):
        return None if d is None else PolyC1(d['coef'], d['lo'], d['hi'])


def read_table(path=TABLE):
    """{'P': (n, value, err), 'nu': (n, value, err)} from the measurement CSV (one row per
    measured point; nu rows of the same density, other seeds, are averaged with the error the
    larger of the mean's claimed error and the seeds' scatter / sqrt(k))."""
    rows = list(csv.DictReader(l for l in open(path) if not l.startswith('#')))
    out = {}
    for q in ('P', 'nu'):
        r = [x for x in rows if x['quantity'] == q]
        by = {}
        for x in r:
            by.setdefault(round(float(x['n']), 4), []).append((float(x['value']), float(x['err'])))
        ns = sorted(by)
        val, err = [], []
        for k in ns:
            v = np.array(by[k])
            m = v[:, 0].mean()
            e = np.sqrt((v[:, 1] ** 2).sum()) / len(v)
            if len(v) > 1:
                e = max(e, v[:, 0].std(ddof=1) / np.sqrt(len(v)))
            val.append(m)
            err.append(e)
        out[q] = (np.array(ns), np.array(val), np.array(err))
    return out


def _wfit(x, y, e, order):
    """Weighted polynomial fit y = sum a_k x^k; coefficients, covariance, chi^2, dof."""
    A = np.vander(x, order + 1, increasing=True) / e[:, None]
    b = y / e
    cov = np.linalg.inv(A.T @ A)
    a = cov @ A.T @ b
    chi2 = float(((A @ a - b) ** 2).sum())
    return a, cov, chi2, len(x) - order - 1


def fit_eos(tab, order=EOS_ORDER, shift=None, shift_n=None):
    """g(r) from the measured P(n): P = sum a_k x^k, x = n/n0 - 1, g = (P - a0) / a1.
    shift = (k, s): the shape coefficients (a2/a1, a3/a1, ...) moved by s sigma along the
    k-th principal axis of their covariance. shift_n = (n, s): P at that density moved by
    s of its error before the fit. Returns (PolyC1, info)."""
    n, P, e = [np.array(v, float) for v in tab['P']]
    if shift_n is not None:
        P = P + shift_n[1] * e * np.isclose(n, shift_n[0], atol=2e-3)
    x = n / N0 - 1.0
    a, cov, chi2, dof = _wfit(x, P, e, order)
    shape = a[2:] / a[1]
    J = np.zeros((order - 1, order + 1))             # d shape / d a
    for k in range(order - 1):
        J[k, 1] = -a[k + 2] / a[1] ** 2
        J[k, k + 2] = 1.0 / a[1]
    cs = J @ cov @ J.T
    w, vec = np.linalg.eigh(cs)
    if shift is not None:
        k, sgn = shift
        shape = shape + sgn * np.sqrt(w[k]) * vec[:, k]
    coef = [0.0, 1.0] + list(shape)
    g = PolyC1(coef, n.min() / N0, n.max() / N0)
    info = dict(a=a.tolist(), chi2=chi2, dof=dof, shape=shape.tolist(),
                shape_err=np.sqrt(np.diag(cs)).tolist(), shape_cov=cs.tolist(),
                axes_sigma=np.sqrt(w).tolist(), axes=vec.T.tolist(),
                dpdn_n0=a[1] / N0, c_t=float(np.sqrt(a[1] / N0)))
    return g, info


def fit_mu(tab, order=MU_ORDER, shift_n=None):
    """h(r) from the measured nu(n): mu = n nu = sum b_k x^k, h = mu / b0. shift_n = (n, s):
    nu at that density moved by s of its error before the fit. Returns (PolyC1, info)."""
    n, nu, e = [np.array(v, float) for v in tab['nu']]
    if shift_n is not None:
        nu = nu + shift_n[1] * e * np.isclose(n, shift_n[0], atol=2e-3)
    x = n / N0 - 1.0
    b, cov, chi2, dof = _wfit(x, n * nu, n * e, order)
    h = PolyC1(list(b / b[0]), n.min() / N0, n.max() / N0)
    return h, dict(b=b.tolist(), chi2=chi2, dof=dof, h=list(b / b[0]),
                   h_err=np.sqrt(np.diag(cov)).tolist())


def parse_shift(s):
    """'A:S' -> (float A, float S), or None."""
    if not s:
        return None
    a, b = s.split(':')
    return float(a), float(b)


def build_models(eos='linear', mu='const', eos_shift=None, eos_shift_n=None, nu_shift=None,
                 table=TABLE):
    """(g or None, h or None) for the command-line choices (None: linear / constant)."""
    tab = read_table(table) if (eos == 'md' or mu == 'md') else None
    g = fit_eos(tab, shift=None if eos_shift is None else (int(eos_shift[0]), eos_shift[1]),
                shift_n=eos_shift_n)[0] if eos == 'md' else None
    h = fit_mu(tab, shift_n=nu_shift)[0] if mu == 'md' else None
    return g, h


class Cavity:
    def __init__(self, n, ma, zeta_over_mu=0.0, beta=1.0, layered=None, delta_up=0.0, delta_down=0.0,
                 t_ramp=1.0, eos=None, mu_model=None):
        self.n, self.h = n, 1.0 / n
        self.eos = eos                  # None: p = c_T^2 (rho - 1); else p = c_T^2 eos(rho)
        self.mu_model = mu_model        # None: constant mu; else mu = mu0 mu_model(rho)
        self.ulid_x = lid_profile(np.arange(n + 1) / n, delta_up, delta_down)   # lid speed at the u faces
        self.t_ramp = t_ramp
        self.mu = 1.0 / RE
        self.zeta = zeta_over_mu * self.mu
        self.ma, self.beta = ma, beta
        yc = (np.arange(n) + 0.5) / n
        ma_y = np.full(n, ma) if layered is None else np.where(yc >= Y_LAYER, ma, layered)
        self.c2 = (1.0 / ma_y ** 2)[None, :]          # c_T^2 per cell row, shape (1, n)
        self.c2max = float(self.c2.max())
        self.rho = np.ones((n, n))
        self.mx = np.zeros((n + 1, n))
        self.my = np.zeros((n, n + 1))
        self.t = 0.0

    # velocities from momenta
    def velocities(self, rho, mx, my):
        n = self.n
        u = np.zeros((n + 1, n))
        v = np.zeros((n, n + 1))
        u[1:n] = mx[1:n] / (0.5 * (rho[:-1] + rho[1:]))
        v[:, 1:n] = my[:, 1:n] / (0.5 * (rho[:, :-1] + rho[:, 1:]))
        return u, v

    def rhs(self, rho, mx, my, t):
        n, h, mu = self.n, self.h, self.mu
        self.ulid = self.ulid_x * smoothstep(t / self.t_ramp if self.t_ramp > 0 else 1.0)
        lam = self.zeta + mu / 3.0
        u, v = self.velocities(rho, mx, my)
        p = self.c2 * (rho - 1.0) if self.eos is None else self.c2 * self.eos(rho)
        div = (u[1:] - u[:-1] + v[:, 1:] - v[:, :-1]) / h          # (n, n)
        drho = -self.beta * (mx[1:] - mx[:-1] + my[:, 1:] - my[:, :-1]) / h

        # x-momentum at the interior u faces i = 1..n-1
        fxx = 0.25 * (mx[:-1] + mx[1:]) * (u[:-1] + u[1:])           # cell centres (n, n)
        myn = 0.5 * (my[:-1] + my[1:])                               # nodes (n-1, n+1)
        un = np.zeros((n - 1, n + 1))
        un[:, 1:n] = 0.5 * (u[1:n, :-1] + u[1:n, 1:])
        fxy = myn * un                                               # zero on the walls (v = 0)
        ug = np.empty((n + 1, n + 2))
        ug[:, 1:-1] = u
        ug[:, 0] = -u[:, 0]
        ug[:, -1] = 2.0 * self.ulid - u[:, -1]                       # lid u = 1
        lap_u = (u[2:] + u[:-2] - 2 * u[1:-1]
                 + ug[1:-1, 2:] + ug[1:-1, :-2] - 2 * u[1:-1]) / h ** 2
        dmx = np.zeros_like(mx)
        if self.mu_model is None:
            visc_x = mu * lap_u + lam * (div[1:] - div[:-1]) / h
        else:
            visc_x, visc_y = self.stress_divergence(rho, u, v, ug, div)
        dmx[1:n] = (-(fxx[1:] - fxx[:-1]) / h - (fxy[:, 1:] - fxy[:, :-1]) / h
                    - (p[1:] - p[:-1]) / h + visc_x)

        # y-momentum at the interior v faces j = 1..n-1
        fyy = 0.25 * (my[:, :-1] + my[:, 1:]) * (v[:, :-1] + v[:, 1:])
        mxn = 0.5 * (mx[:, :-1] + mx[:, 1:])                         # nodes (n+1, n-1)
        vn = np.zeros((n + 1, n - 1))
        vn[1:n] = 0.5 * (v[:-1, 1:n] + v[1:, 1:n])
        fyx = mxn * vn
        vg = np.empty((n + 2, n + 1))
        vg[1:-1] = v
        vg[0] = -v[0]
        vg[-1] = -v[-1]
        lap_v = (vg[2:, 1:-1] + vg[:-2, 1:-1] - 2 * v[:, 1:-1]
                 + v[:, 2:] + v[:, :-2] - 2 * v[:, 1:-1]) / h ** 2
        dmy = np.zeros_like(my)
        if self.mu_model is None:
            visc_y = mu * lap_v + lam * (div[:, 1:] - div[:, :-1]) / h
        dmy[:, 1:n] = (-(fyy[:, 1:] - fyy[:, :-1]) / h - (fyx[1:] - fyx[:-1]) / h
                       - (p[:, 1:] - p[:, :-1]) / h + visc_y)
        return drho, dmx, dmy

    def stress_divergence(self, rho, u, v, ug, div):
        """div tau at the interior u and v faces for mu = mu0 mu_model(rho) (cells),
        tau = mu (grad u + grad u^T - 2/3 div u I) + zeta div u I: tau_xx, tau_yy at the cell
        centres, tau_xy at the nodes with mu the mean of the (up to) four cells around the node.
        Wall nodes use the same ghost values as the Laplacian; for constant mu this is the
        default form mu lap u + (zeta + mu/3) grad div u to round-off."""
        n, h = self.n, self.h
        mu_c = self.mu * self.mu_model(rho)
        lam_c = self.zeta - 2.0 / 3.0 * mu_c
        txx = 2.0 * mu_c * (u[1:] - u[:-1]) / h + lam_c * div
        tyy = 2.0 * mu_c * (v[:, 1:] - v[:, :-1]) / h + lam_c * div
        mp = np.pad(mu_c, 1, mode='edge')
        mu_n = 0.25 * (mp[:-1, :-1] + mp[1:, :-1] + mp[:-1, 1:] + mp[1:, 1:])   # (n+1, n+1)
        vg = np.empty((n + 2, n + 1))
        vg[1:-1] = v
        vg[0] = -v[0]
        vg[-1] = -v[-1]
        txy = mu_n * ((ug[:, 1:] - ug[:, :-1]) + (vg[1:] - vg[:-1])) / h         # (n+1, n+1)
        fx = (txx[1:] - txx[:-1]) / h + (txy[1:n, 1:] - txy[1:n, :-1]) / h
        fy = (tyy[:, 1:] - tyy[:, :-1]) / h + (txy[1:, 1:n] - txy[:-1, 1:n]) / h
        return fx, fy

    def dt(self):
        u, v = self.velocities(self.rho, self.mx, self.my)
        umax = max(np.abs(u).max(), np.abs(v).max(), 1.0)
        c2max = self.c2max if self.eos is None else float(
            (self.c2 * self.eos.deriv(self.rho)).max())
        lam_a = (np.sqrt(self.beta * c2max) + umax) * 2 * np.sqrt(2) / self.h
        if self.mu_model is None:
            nu = (4.0 / 3.0 * self.mu + self.zeta) / self.rho.min()
        else:
            nu = float(((4.0 / 3.0 * self.mu * self.mu_model(self.rho) + self.zeta)
                        / self.rho).max())
        lam_v = 8 * nu / self.h ** 2 + 0 * umax
        return 0.9 / (lam_a / np.sqrt(3) + lam_v / 2.51)

    def step(self, dt):
        q0 = (self.rho, self.mx, self.my)
        t = self.t
        k = self.rhs(*q0, t)
        q1 = tuple(a + dt * b for a, b in zip(q0, k))
        k = self.rhs(*q1, t + dt)
        q2 = tuple(0.75 * a + 0.25 * (b + dt * c) for a, b, c in zip(q0, q1, k))
        k = self.rhs(*q2, t + 0.5 * dt)
        self.rho, self.mx, self.my = (a / 3.0 + 2.0 / 3.0 * (b + dt * c)
                                      for a, b, c in zip(q0, q2, k))
        self.t += dt

    def fields(self):
        u, v = self.velocities(self.rho, self.mx, self.my)
        return self.rho, u, v

    def run(self, tol=1e-7, t_max=400.0, check_every=2000, log=None):
        """March to steady state. Residual: max-norm change per unit time of u, v and Cp."""
        history = []
        dt = self.dt()
        t0 = time.time()
        steps = 0
        while True:
            rho0, u0, v0 = self.fields()
            rho0 = rho0.copy()
            t_start = self.t
            for k in range(check_every):
                if k and k % 200 == 0 and (self.eos is not None or self.mu_model is not None):
                    dt = self.dt()           # the local sound speed / viscosity vary with rho
                self.step(dt)
            steps += check_every
            rho1, u1, v1 = self.fields()
            span = self.t - t_start
            res = max(np.abs(u1 - u0).max(), np.abs(v1 - v0).max(),
                      (np.abs(rho1 - rho0) * self.c2).max()) / span
            if not np.isfinite(res):
                raise RuntimeError(f'blew up at t = {self.t}')
            history.append((self.t, res))
            if log:
                log(f'  t = {self.t:8.3f}  steps = {steps:7d}  residual = {res:.3e}  '
                    f'rho in [{rho1.min():.4f}, {rho1.max():.4f}]  wall {time.time() - t0:6.0f} s')
            dt = self.dt()
            if res < tol or self.t >= t_max:
                break
        return dict(t=self.t, steps=steps, dt=dt, residual=res, wall_s=time.time() - t0,
                    converged=bool(res < tol), history=history)


# ---------------------------------------------------------------- sampling

def interp2(xg, yg, f, xs, ys):
    """Bilinear interpolation of f on the rectilinear grid (xg, yg) at the points (xs, ys)."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    i = np.clip(np.searchsorted(xg, xs) - 1, 0, len(xg) - 2)
    j = np.clip(np.searchsorted(yg, ys) - 1, 0, len(yg) - 2)
    a = np.clip((xs - xg[i]) / (xg[i + 1] - xg[i]), 0, 1)
    b = np.clip((ys - yg[j]) / (yg[j + 1] - yg[j]), 0, 1)
    return ((1 - a) * (1 - b) * f[i, j] + a * (1 - b) * f[i + 1, j]
            + (1 - a) * b * f[i, j + 1] + a * b * f[i + 1, j + 1])


class Solution:
    def __init__(self, path):
        d = np.load(path, allow_pickle=False)
        self.rho, self.u, self.v = d['rho'], d['u'], d['v']
        self.meta = json.loads(str(d['meta']))
        self.ma = self.meta['ma']
        n = self.n = self.rho.shape[0]
        h = 1.0 / n
        c = (np.arange(n) + 0.5) * h
        faces = np.arange(n + 1) * h
        ext = np.concatenate(([0.0], c, [1.0]))
        # u with its wall values (0 at the bottom, the lid speed at the top, 0 on the side walls)
        ue = np.zeros((n + 1, n + 2))
        ue[:, 1:-1] = self.u
        ue[1:n, -1] = lid_profile(faces, self.meta.get('delta_up', 0.0))[1:n]
        self.ugrid = (faces, ext, ue)
        ve = np.zeros((n + 2, n + 1))
        ve[1:-1] = self.v
        self.vgrid = (ext, faces, ve)
        self.rgrid = (c, c, self.rho)
        c2 = (1.0 / np.array(self.meta['ma_rows']) ** 2)[None, :]
        g = PolyC1.from_dict(self.meta.get('eos_model'))
        # p / (rho0 V^2), up to a constant
        self.cp = c2 * (self.rho - 1.0) if g is None else c2 * g(self.rho)
        self.cpgrid = (c, c, self.cp)

    def at(self, xs, ys):
        u = interp2(*self.ugrid, xs, ys)
        v = interp2(*self.vgrid, xs, ys)
        r = interp2(*self.rgrid, xs, ys)
        cp = interp2(*self.cpgrid, xs, ys)
        return u, v, r, cp

    def centre_mean(self):
        """rho and Cp averaged over x = 1/2, y = 0.82 .. 0.96 (the runs' VV' stations)."""
        ys = np.round(np.arange(0.82, 0.9601, 0.01), 3)
        _, _, r, cp = self.at(np.full_like(ys, 0.5), ys)
        return r.mean(), cp.mean()

    def dd(self, s):
        """u, v, dn = rho / rho_centre - 1, dCp = Cp - Cp_centre along DD' at x = y = s."""
        s = np.asarray(s, float)
        u, v, r, cp = self.at(s, s)
        r0, cp0 = self.centre_mean()
        return u, v, r / r0 - 1.0, cp - cp0


def solve(n, ma, zeta, beta, layered, tol, out, init=None, t_max=400.0, quiet=False,
          delta_up=0.0, eos=None, mu_model=None, labels=None):
    """eos, mu_model: PolyC1 g and h (None: the linear EOS and constant mu); labels: what to
    record about them in the run's meta."""
    cav = Cavity(n, ma, zeta, beta, layered, delta_up=delta_up, t_ramp=0.0 if init else 1.0,
                 eos=eos, mu_model=mu_model)
    if init:
        d = np.load(init)
        if d['rho'].shape[0] == n:
            rho = d['rho']
            # start from the stored velocities and Cp, re-scaled to this Ma (clipped to
            # [0.5, 2] and renormalised: only the start of the march)
            old = json.loads(str(d['meta']))
            c2_old = (1.0 / np.array(old['ma_rows']) ** 2)[None, :]
            g_old = PolyC1.from_dict(old.get('eos_model'))
            cp = c2_old * (rho - 1.0) if g_old is None else c2_old * g_old(rho)
            rho = np.clip(1.0 + cp / cav.c2 if eos is None else eos.inverse(cp / cav.c2),
                          0.5, 2.0)
            rho *= n * n / rho.sum()
            u, v = d['u'], d['v']
            cav.rho = rho
            cav.mx[1:n] = u[1:n] * 0.5 * (rho[:-1] + rho[1:])
            cav.my[:, 1:n] = v[:, 1:n] * 0.5 * (rho[:, :-1] + rho[:, 1:])
    log = None if quiet else (lambda s: print(f'[{os.path.basename(out)}]{s}', flush=True))
    info = cav.run(tol=tol, t_max=t_max, log=log)
    rho, u, v = cav.fields()
    yc = (np.arange(n) + 0.5) / n
    ma_rows = np.full(n, ma) if layered is None else np.where(yc >= Y_LAYER, ma, layered)
    meta = dict(n=n, ma=ma, zeta_over_mu=zeta, beta=beta, layered=layered, tol=tol,
                delta_up=delta_up, rho_min=float(rho.min()), rho_max=float(rho.max()),
                ma_rows=ma_rows.tolist(), init=init, mass=float(rho.mean()),
                eos_model=None if eos is None else eos.to_dict(),
                mu_model=None if mu_model is None else mu_model.to_dict(),
                **(labels or {}),
                **{k: info[k] for k in ('t', 'steps', 'dt', 'residual', 'wall_s', 'converged')})
    np.savez(out, rho=rho, u=u, v=v, meta=json.dumps(meta),
             history=np.array(info['history']))
    if not quiet:
        print(f'[{os.path.basename(out)}] done: ' + json.dumps(
            {k: meta[k] for k in ('n', 'ma', 'zeta_over_mu', 'beta', 'layered', 'delta_up', 't',
                                  'steps', 'dt', 'residual', 'wall_s', 'converged', 'mass',
                                  'rho_min', 'rho_max')}), flush=True)
    return meta


if __name__ == '__main__' and len(sys.argv) > 1 and sys.argv[1] == 'solve':
    ap = argparse.ArgumentParser()
    ap.add_argument('cmd')
    ap.add_argument('--n', type=int, default=64)
    ap.add_argument('--ma', type=float, default=0.2)
    ap.add_argument('--zeta', type=float, default=0.0)
    ap.add_argument('--beta', type=float, default=1.0)
    ap.add_argument('--layered', type=float, default=None)
    ap.add_argument('--tol', type=float, default=1e-7)
    ap.add_argument('--t-max', type=float, default=400.0)
    ap.add_argument('--init', default=None)
    ap.add_argument('--delta-up', type=float, default=0.0)
    ap.add_argument('--out', required=True)
    ap.add_argument('--eos', choices=('linear', 'md'), default='linear',
                    help='md: p = p0 + c_T^2 rho0 g(rho/rho0), g fitted to the measured P(n)')
    ap.add_argument('--mu', choices=('const', 'md'), default='const',
                    help='md: mu = mu0 h(rho/rho0), h fitted to the measured n nu(n)')
    ap.add_argument('--table', default=TABLE, help='the measurement CSV')
    ap.add_argument('--eos-shift', default=None,
                    help='K:S, the EOS shape moved by S sigma along principal axis K')
    ap.add_argument('--eos-shift-n', default=None, help='N:S, P(N) moved by S errors')
    ap.add_argument('--nu-shift', default=None, help='N:S, nu(N) moved by S errors')
    a = ap.parse_args()
    es, esn, ns = parse_shift(a.eos_shift), parse_shift(a.eos_shift_n), parse_shift(a.nu_shift)
    g, hh = build_models(a.eos, a.mu, es, esn, ns, a.table)
    solve(a.n, a.ma, a.zeta, a.beta, a.layered, a.tol, a.out, a.init, a.t_max,
          delta_up=a.delta_up, eos=g, mu_model=hh,
          labels=dict(eos=a.eos, mu=a.mu, eos_shift=a.eos_shift, eos_shift_n=a.eos_shift_n,
                      nu_shift=a.nu_shift))


# ---------------------------------------------------------------- the set of runs

DELTA = 0.1            # upstream lid-corner ramp of the prediction runs (see the report)
MAS = (0.20, 0.416, 0.83)
ZETAS = (0.0, 1.0)
BASE_MA = 0.05


def run_name(n, ma, zeta, delta, layered=None):
    lay = '' if layered is None else f'_lay{layered:g}'
    return f'n{n}_ma{ma:g}_z{zeta:g}_d{delta:g}{lay}'


def jobs():
    """(n, ma, zeta, delta_up, layered) in order of priority; a run other than a Ma = 0.05
    baseline starts from the baseline of the same grid and delta_up."""
    base = lambda n, d: (n, BASE_MA, 0.0, d, None)
    preds = lambda n: [(n, ma, z, DELTA, None) for ma in MAS[::-1] for z in ZETAS]
    extras = lambda n: ([(n, 0.416, 0.0, DELTA, BASE_MA), (n, 0.416, 0.0, 0.0, None),
                         (n, 0.83, 0.0, DELTA, BASE_MA), (n, 0.20, 0.0, DELTA, BASE_MA),
                         (n, 0.20, 0.0, 0.0, None)])
    # 128^2: only Ma_T = 0.416, zeta/mu = 0, to --tol 1e-6 (time budget: the 128^2 Ma_T =
    # 0.83 run needed > 20 min and stalled near 1e-6); the 64^2 runs give the rest
    return ([base(128, DELTA), base(64, DELTA), base(64, 0.0)] + preds(64) + extras(64)
            + [(128, 0.416, 0.0, DELTA, None)])


def _job(args):
    work, n, ma, z, d, lay, tol = args
    out = os.path.join(work, run_name(n, ma, z, d, lay) + '.npz')
    init = None if (ma == BASE_MA and lay is None) else os.path.join(
        work, run_name(n, BASE_MA, 0.0, d) + '.npz')
    if n == 128 and ma != BASE_MA:
        tol = max(tol, 1e-6)
    try:
        solve(n, ma, z, 1.0, lay, tol, out + '.tmp.npz', init=init, delta_up=d)
        os.replace(out + '.tmp.npz', out)
    except Exception as e:                                  # reported, the others go on
        print(f'[{os.path.basename(out)}] FAILED: {e}', flush=True)
    return out


def run_all(work, tol, workers=2, only=None):
    """Runs the missing runs of jobs(), `workers` at a time, each as soon as its start
    field exists (stored runs are reused)."""
    from concurrent.futures import ProcessPoolExecutor, wait, FIRST_COMPLETED
    os.makedirs(work, exist_ok=True)
    path = lambda j: os.path.join(work, run_name(*j) + '.npz')
    dep = lambda j: None if (j[1] == BASE_MA and j[4] is None) else path(
        (j[0], BASE_MA, 0.0, j[3], None))
    pending = [j for j in jobs() if not os.path.exists(path(j))]
    if only is not None:
        pending = pending[:only]
    running = {}
    with ProcessPoolExecutor(workers) as ex:
        while pending or running:
            for j in list(pending):
                if len(running) >= workers:
                    break
                if dep(j) is None or os.path.exists(dep(j)):
                    pending.remove(j)
                    running[ex.submit(_job, (work, *j, tol))] = j
            if not running:                                  # a dependency failed
                print('cannot start:', pending, flush=True)
                break
            done, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for f in done:
                running.pop(f)


if __name__ == '__main__' and len(sys.argv) > 1 and sys.argv[1] == 'runs':
    ap = argparse.ArgumentParser()
    ap.add_argument('cmd')
    ap.add_argument('--work', default='/tmp/compressible-cavity')
    ap.add_argument('--tol', type=float, default=1e-7)
    a = ap.parse_args()
    run_all(a.work, a.tol)


# ---------------------------------------------------------------- analysis and outputs

STATIONS = (0.85, 0.90, 0.93, 0.95)
MEASURED = {0.20: ['cavity-re50'],
            0.416: ['cavity-immiscible (seeds 1/2)', 'cavity-immiscible (seeds 3/4)'],
            0.83: ['cavity-immiscible-half']}


def read_ref(name):
    rows = [l for l in open(os.path.join(REF, name)) if not l.startswith('#')]
    r = list(csv.DictReader(rows))
    return {k: np.array([float(x[k]) for x in r]) for k in r[0]}


def read_measured():
    rows = list(csv.DictReader(open(os.path.join(HERE, 'corner.csv'))))
    out = {}
    for r in rows:
        out.setdefault(r['case'], {})[round(float(r['x_over_L']), 3)] = {
            k: float(r[k]) for k in ('ma2', 'dn', 'dn_se', 'pred', 'eu', 'ev', 'se')}
    return out


def measured_at(meas, ma, x):
    """eu, ev, se, dn at station x: one case, or the mean of the two seed pairs."""
    rs = [meas[c][round(x, 3)] for c in MEASURED[ma] if round(x, 3) in meas.get(c, {})]
    if not rs:
        return None
    k = len(rs)
    return dict(eu=sum(r['eu'] for r in rs) / k, ev=sum(r['ev'] for r in rs) / k,
                se=np.sqrt(sum(r['se'] ** 2 for r in rs)) / k,
                dn=sum(r['dn'] for r in rs) / k, case=' + '.join(MEASURED[ma]))


def load(work, *key):
    p = os.path.join(work, run_name(*key) + '.npz')
    return Solution(p) if os.path.exists(p) else None


def validation(work, say):
    say('## Runs')
    say('| run | grid | Ma_T | zeta/mu | delta_up | layered | t end | steps | dt | residual | '
        'rho min..max | wall s |')
    say('|---|---|---|---|---|---|---|---|---|---|---|---|')
    for j in jobs():
        s = load(work, *j)
        if s is None:
            say(f'| {run_name(*j)} | missing |')
            continue
        m = s.meta
        say(f"| {run_name(*j)} | {m['n']}² | {m['ma']} | {m['zeta_over_mu']:g} | "
            f"{m['delta_up']:g} | {m['layered'] if m['layered'] is not None else '-'} | "
            f"{m['t']:.1f} | {m['steps']} | {m['dt']:.2e} | {m['residual']:.1e} | "
            f"{m['rho_min']:.3f}..{m['rho_max']:.3f} | {m['wall_s']:.0f} |")

    say('\n## Validation 1: Ma_T = 0.05 against the incompressible reference (256² ns-solver)')
    dd, vm = read_ref('dd.csv'), read_ref('vm.csv')
    sd, sv = dd['x'] / L_REF, vm['y'] / L_REF
    say('| grid | delta_up | cut | range | max abs(u-u_ref)/V (at) | max abs(v-v_ref)/V (at) |')
    say('|---|---|---|---|---|---|')
    sols = {}
    for n in (64, 128):
        for d in (0.0, DELTA):
            s = load(work, n, BASE_MA, 0.0, d, None)
            if s is None:
                continue
            sols[n, d] = s
            for cut, t, ref in (("DD'", sd, dd), ('x = L/2', sv, vm)):
                for lo, hi in ((0.05, 0.95), (0.05, 0.85), (0.86, 0.95)):
                    m = (t >= lo - 1e-9) & (t <= hi + 1e-9)
                    xs = t[m]
                    if cut == "DD'":
                        u, v, _, _ = s.at(xs, xs)
                    else:
                        u, v, _, _ = s.at(np.full_like(xs, 0.5), xs)
                    eu = np.abs(u - ref['u'][m] / V_REF)
                    ev = np.abs(v - ref['v'][m] / V_REF)
                    say(f'| {n}² | {d:g} | {cut} | [{lo}, {hi}] | {eu.max():.2e} '
                        f'({xs[eu.argmax()]:.2f}) | {ev.max():.2e} ({xs[ev.argmax()]:.2f}) |')
    if (64, 0.0) in sols and (128, 0.0) in sols:
        xs = sd[(sd >= 0.05 - 1e-9) & (sd <= 0.95 + 1e-9)]
        a, b = sols[64, 0.0].at(xs, xs), sols[128, 0.0].at(xs, xs)
        say(f"\n64² vs 128² (delta_up 0) on DD' [0.05, 0.95]: max abs du = "
            f"{np.abs(a[0] - b[0]).max():.2e}, dv = {np.abs(a[1] - b[1]).max():.2e}")
        m = (dd['x'] / L_REF >= 0.05 - 1e-9) & (dd['x'] / L_REF <= 0.95 + 1e-9)
        say(f"(reference's own 128²-vs-256² change there: max {dd['grid_change'][m].max():.2e})")

    say('\n## Validation 2: density excess along DD\' against dCp * Ma_T^2')
    meas = read_measured()
    ns_dcp = {x: meas['cavity-re50'][x]['pred'] / meas['cavity-re50'][x]['ma2']
              for x in (0.85, 0.90, 0.93)}
    say("dCp = Cp(s,s) - mean Cp(x = 1/2, y = 0.82..0.96); ns = the ns-solver 128² reference "
        "(corner.csv pred / ma2); dn = rho / mean rho(same centre-line points) - 1.")
    say('| x/L | dCp ns 128² | ' + ' | '.join(
        f'dCp own {n}² d{d:g}' for (n, d) in sorted(sols)) + ' |')
    say('|---|---|' + '---|' * len(sols))
    for x in (0.85, 0.90, 0.93):
        say(f'| {x} | {ns_dcp[x]:.4f} | ' + ' | '.join(
            f'{sols[k].dd([x])[3][0]:.4f}' for k in sorted(sols)) + ' |')
    say('\n| grid | delta_up | Ma_T | zeta/mu | x/L | dn solver | dCp_inc Ma² (own) | ratio | '
        'dCp_ns Ma² | MD measured dn |')
    say('|---|---|---|---|---|---|---|---|---|---|')
    for n in (128, 64):
        for d in (0.0, DELTA):
            base = sols.get((n, d))
            if base is None:
                continue
            for ma, z in ((BASE_MA, 0.0), (0.20, 0.0), (0.416, 0.0), (0.416, 1.0), (0.83, 0.0)):
                s = base if ma == BASE_MA else load(work, n, ma, z, d, None)
                if s is None:
                    continue
                for x in (0.85, 0.90, 0.93):
                    dn = s.dd([x])[2][0]
                    pr = base.dd([x])[3][0] * ma ** 2
                    mm = measured_at(meas, ma, x) if ma in MEASURED else None
                    say(f'| {n}² | {d:g} | {ma} | {z:g} | {x} | {dn:.5f} | {pr:.5f} | '
                        f'{dn / pr:.3f} | {ns_dcp[x] * ma ** 2:.5f} | '
                        f"{'%.4f' % mm['dn'] if mm else '-'} |")


def prediction_rows(work):
    meas = read_measured()
    rows = []
    for j in jobs():
        n, ma, z, d, lay = j
        if ma == BASE_MA and lay is None:
            continue
        s, base = load(work, *j), load(work, n, BASE_MA, 0.0, d, None)
        if s is None or base is None:
            continue
        xs = np.array(STATIONS)
        u, v, dn, _ = s.dd(xs)
        u0, v0, _, _ = base.dd(xs)
        for k, x in enumerate(xs):
            m = measured_at(meas, ma, x)
            rows.append(dict(ma_t=ma, zeta_over_mu=z, x_over_L=x, du=u[k] - u0[k],
                             dv=v[k] - v0[k], dn=dn[k],
                             eu=m['eu'] if m else '', ev=m['ev'] if m else '',
                             se=m['se'] if m else '', dn_meas=m['dn'] if m else '',
                             grid=n, delta_up=d,
                             model='uniform' if lay is None else
                             f'layered: Ma_T below y/L = {Y_LAYER} is {lay:g}',
                             measured_case=m['case'] if m else ''))
    return rows


def write_csv(rows, path):
    with open(path, 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f'{x:.5g}' if isinstance(x, float) else x) for k, x in r.items()})


def prediction_table(rows, say):
    say('\n## Prediction: (u_c - u_inc)/V, (v_c - v_inc)/V along DD\' (u_inc: Ma_T = 0.05, same '
        'grid and delta_up), beside the MD runs (corner.csv; Ma_T = 0.416: mean of the two seed '
        'pairs)')
    say('| grid | delta_up | model | Ma_T | zeta/mu | x/L | du % | dv % | dn % | measured eu % | '
        'ev % | se % | measured dn % |')
    say('|---|---|---|---|---|---|---|---|---|---|---|---|---|')
    f = lambda x: '-' if x == '' else f'{100 * x:+.2f}'
    for r in rows:
        say(f"| {r['grid']}² | {r['delta_up']:g} | {r['model']} | {r['ma_t']} | "
            f"{r['zeta_over_mu']:g} | {r['x_over_L']:.2f} | {100 * r['du']:+.2f} | "
            f"{100 * r['dv']:+.2f} | {100 * r['dn']:+.2f} | {f(r['eu'])} | {f(r['ev'])} | "
            f"{'-' if r['se'] == '' else '%.2f' % (100 * r['se'])} | {f(r['dn_meas'])} |")


def plot(work, png, n=64):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    meas = read_measured()
    xs = np.linspace(0.80, 0.98, 73)
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    colours = {0.20: 'tab:blue', 0.416: 'tab:orange', 0.83: 'tab:red'}
    base = load(work, n, BASE_MA, 0.0, DELTA, None)
    for ma, col in colours.items():
        for z, ls in zip(ZETAS, ('-', '--')):
            s = load(work, n, ma, z, DELTA, None)
            if s is None or base is None:
                continue
            u, v, dn, _ = s.dd(xs)
            u0, v0, _, _ = base.dd(xs)
            lab = f'compressible NS, Ma_T = {ma}, ζ/μ = {z:g}'
            ax[0].plot(xs, 100 * (u - u0), ls, color=col, label=lab)
            ax[1].plot(xs, 100 * (v - v0), ls, color=col, label=lab)
            ax[2].plot(xs, 100 * dn, ls, color=col, label=lab)
        s = load(work, n, ma, 0.0, DELTA, BASE_MA)
        if s is not None and base is not None:
            u, v, dn, _ = s.dd(xs)
            u0, v0, _, _ = base.dd(xs)
            lab = f'layered (Ma_T = {ma} for y/L ≥ {Y_LAYER}, 0.05 below), ζ/μ = 0'
            ax[0].plot(xs, 100 * (u - u0), ':', color=col, lw=2, label=lab)
            ax[1].plot(xs, 100 * (v - v0), ':', color=col, lw=2, label=lab)
            ax[2].plot(xs, 100 * dn, ':', color=col, lw=2, label=lab)
        s, b2 = load(work, 128, ma, 0.0, DELTA, None), load(work, 128, BASE_MA, 0.0, DELTA, None)
        if n != 128 and s is not None and b2 is not None:
            u, v, dn, _ = s.dd(xs)
            u0, v0, _, _ = b2.dd(xs)
            lab = f'the same on 128², Ma_T = {ma}, ζ/μ = 0'
            ax[0].plot(xs, 100 * (u - u0), '-.', color=col, lw=1, label=lab)
            ax[1].plot(xs, 100 * (v - v0), '-.', color=col, lw=1, label=lab)
            ax[2].plot(xs, 100 * dn, '-.', color=col, lw=1, label=lab)
        for case, mk in zip(MEASURED[ma], 'os'):
            rs = sorted(meas[case].items())
            t = np.array([x for x, _ in rs])
            se = np.array([100 * r['se'] for _, r in rs])
            lab = f'MD: {case}'
            ax[0].errorbar(t, [100 * r['eu'] for _, r in rs], yerr=se, fmt=mk, color=col,
                           ms=4, mfc='none', capsize=2, label=lab)
            ax[1].errorbar(t, [100 * r['ev'] for _, r in rs], yerr=se, fmt=mk, color=col,
                           ms=4, mfc='none', capsize=2, label=lab)
            ax[2].errorbar(t, [100 * r['dn'] for _, r in rs],
                           yerr=[100 * r['dn_se'] for _, r in rs], fmt=mk, color=col, ms=4,
                           mfc='none', capsize=2, label=lab)
    for a, comp in zip(ax[:2], 'uv'):
        a.axhline(0, color='k', lw=0.8)
        a.set_xlabel("x/L = y/L along DD′")
        a.set_ylabel(f'({comp} − {comp}_inc) / V (%)')
        a.set_title(f'{comp}: compressible − incompressible ({n}², upstream lid ramp {DELTA:g} L)')
    ax[2].set_xlabel("x/L = y/L along DD′")
    ax[2].set_ylabel('Δn/n against the centre line y/L = 0.82–0.96 (%)')
    ax[2].set_title('density excess')
    ax[2].legend(fontsize=6, loc='upper left')
    ax[2].set_ylim(0, 80)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def logged(path, body):
    """Run body(say): every line it says is printed and then written to `path`."""
    lines = []

    def say(s):
        print(s, flush=True)
        lines.append(s)
    body(say)
    open(path, 'w').write('\n'.join(lines) + '\n')


def figures(work):
    def body(say):
        validation(work, say)
        rows = prediction_rows(work)
        prediction_table(rows, say)
        write_csv(rows, os.path.join(HERE, 'compressible.csv'))
        plot(work, os.path.join(HERE, 'compressible.png'))
    logged(os.path.join(work, 'summary.md'), body)


if __name__ == '__main__' and len(sys.argv) > 1 and sys.argv[1] in ('figures', 'all'):
    ap = argparse.ArgumentParser()
    ap.add_argument('cmd')
    ap.add_argument('--work', default='/tmp/compressible-cavity')
    ap.add_argument('--tol', type=float, default=1e-7)
    a = ap.parse_args()
    if a.cmd == 'all':
        run_all(a.work, a.tol)
    figures(a.work)


# ---------------------------------------------------------------- the measured EOS and viscosity
# `constitutive`: Ma_T = 0.416, zeta = 0, delta_up = 0.1, each run from the Ma_T = 0.05
# (linear EOS, constant mu) baseline of its grid, which stays the reference u_inc of every
# variant. Variants: (eos, mu) in linear/md x const/md on 64^2, md/md on 128^2, and on 64^2
# md/md with the measurements moved by their errors (EOS shape along its two principal axes,
# nu at each measured density by +1 se).

CONST_MA = 0.416
VARIANTS = [('linear', 'const'), ('md', 'const'), ('linear', 'md'), ('md', 'md')]


def const_name(n, eos, mu, eos_shift=None, nu_shift=None):
    s = run_name(n, CONST_MA, 0.0, DELTA) + f'_eos{eos}_mu{mu}'
    if eos_shift:
        s += '_es' + eos_shift.replace(':', 'x')
    if nu_shift:
        s += '_ns' + nu_shift.replace(':', 'x')
    return s


def const_jobs(grids=(64, 128)):
    """(n, eos, mu, eos_shift, nu_shift) in order of priority."""
    tab = read_table()
    j = [(64, e, m, None, None) for e, m in VARIANTS]
    j += [(64, 'md', 'md', f'{k}:1', None) for k in (0, 1)]
    j += [(64, 'md', 'md', None, f'{n:g}:1') for n in tab['nu'][0]]
    if 128 in grids:
        j += [(128, 'md', 'md', None, None)]
    return j


def run_constitutive(work, tol, grids=(64, 128)):
    """The missing runs of const_jobs(), one at a time (one core)."""
    os.makedirs(work, exist_ok=True)
    for n, e, m, es, ns in const_jobs(grids):
        out = os.path.join(work, const_name(n, e, m, es, ns) + '.npz')
        if os.path.exists(out):
            continue
        init = os.path.join(work, run_name(n, BASE_MA, 0.0, DELTA) + '.npz')
        g, h = build_models(e, m, parse_shift(es), None, parse_shift(ns))
        try:
            solve(n, CONST_MA, 0.0, 1.0, None, max(tol, 1e-6) if n == 128 else tol,
                  out + '.tmp.npz', init=init, delta_up=DELTA, eos=g, mu_model=h,
                  labels=dict(eos=e, mu=m, eos_shift=es, eos_shift_n=None, nu_shift=ns))
            os.replace(out + '.tmp.npz', out)
        except Exception as ex:                                  # reported, the others go on
            print(f'[{os.path.basename(out)}] FAILED: {ex}', flush=True)


def constitutive_outputs(work, say):
    meas = read_measured()
    tab = read_table()
    g, gi = fit_eos(tab)
    h, hi = fit_mu(tab)
    say('## Fits to md_table2_eos_visc.csv')
    say(f"P(n) = sum a_k x^k, x = n/{N0} - 1: a = {np.round(gi['a'], 5).tolist()}, "
        f"chi2 = {gi['chi2']:.2f} / {gi['dof']} dof; dP/dn(n0) = {gi['dpdn_n0']:.3f} "
        f"(c_T = {gi['c_t']:.4f})")
    say(f"g(r) = x + {gi['shape'][0]:.4f} x^2 + {gi['shape'][1]:.4f} x^3 (x = r - 1), errors "
        f"{gi['shape_err'][0]:.4f} / {gi['shape_err'][1]:.4f}, principal-axis sigmas "
        f"{np.round(gi['axes_sigma'], 4).tolist()} along {np.round(gi['axes'], 3).tolist()}; "
        f"used on r in [{g.lo:.4f}, {g.hi:.4f}], linear outside")
    say(f"mu(n) = n nu(n) = sum b_k x^k: b = {np.round(hi['b'], 5).tolist()}, chi2 = "
        f"{hi['chi2']:.2f} / {hi['dof']} dof; h(r) = {np.round(hi['h'], 4).tolist()} "
        f"(coefficients of x^0..), used on r in [{h.lo:.4f}, {h.hi:.4f}], linear outside")
    say('\n| r = rho/rho0 | 0.85 | 0.90 | 0.95 | 1.05 | 1.10 | 1.15 | 1.20 | 1.25 | 1.4 |')
    say('|---|---|---|---|---|---|---|---|---|---|')
    rr = np.array([0.85, 0.90, 0.95, 1.05, 1.10, 1.15, 1.20, 1.25, 1.4])
    say('| g(r) (linear: r - 1) | ' + ' | '.join(f'{x:+.4f}' for x in g(rr)) + ' |')
    say("| g'(r) | " + ' | '.join(f'{x:.3f}' for x in g.deriv(rr)) + ' |')
    say('| h(r) | ' + ' | '.join(f'{x:.4f}' for x in h(rr)) + ' |')

    xs = np.array(STATIONS)
    rows = []
    for n, e, m, es, ns in const_jobs():
        p = os.path.join(work, const_name(n, e, m, es, ns) + '.npz')
        b = load(work, n, BASE_MA, 0.0, DELTA, None)
        if not os.path.exists(p) or b is None:
            continue
        s = Solution(p)
        u, v, dn, _ = s.dd(xs)
        u0, v0, _, _ = b.dd(xs)
        for k, x in enumerate(xs):
            mm = measured_at(meas, CONST_MA, x)
            rows.append(dict(grid=n, eos=e, mu=m, eos_shift=es or '', nu_shift=ns or '',
                             x_over_L=x, du=u[k] - u0[k], dv=v[k] - v0[k], dn=dn[k],
                             eu=mm['eu'], ev=mm['ev'], se=mm['se'], dn_meas=mm['dn'],
                             rho_max=s.meta['rho_max'], rho_min=s.meta['rho_min'],
                             residual=s.meta['residual'], wall_s=s.meta['wall_s']))
    if not rows:
        return rows
    say('\n## Runs')
    say('| grid | eos | mu | eos shift | nu shift | t end | steps | dt | residual | '
        'rho min..max | wall s |')
    say('|---|---|---|---|---|---|---|---|---|---|---|')
    for n, e, m, es, ns in const_jobs():
        p = os.path.join(work, const_name(n, e, m, es, ns) + '.npz')
        if os.path.exists(p):
            mt = Solution(p).meta
            say(f"| {n}² | {e} | {m} | {es or '-'} | {ns or '-'} | {mt['t']:.1f} | "
                f"{mt['steps']} | {mt['dt']:.2e} | {mt['residual']:.1e} | "
                f"{mt['rho_min']:.3f}..{mt['rho_max']:.3f} | {mt['wall_s']:.0f} |")
    key = lambda r: (r['grid'], r['eos'], r['mu'], r['eos_shift'], r['nu_shift'])
    ref = {r['x_over_L']: r for r in rows if key(r) == (64, 'linear', 'const', '', '')}
    say('\n## Ma_T = 0.416: (u_c - u_inc)/V, (v_c - v_inc)/V, dn = rho/rho_centre - 1 on DD\' '
        '(%), beside the MD (mean of the two seed pairs); gap closed = (d - d_linear,const) / '
        '(measured - d_linear,const)')
    say('| grid | EOS | mu | shift | x/L | du | dv | dn | eu | ev | se | dn MD | '
        'u gap closed | v gap closed |')
    say('|---|---|---|---|---|---|---|---|---|---|---|---|---|---|')
    for r in rows:
        a = ref.get(r['x_over_L'])
        fu = fv = '-'
        if a is not None and r['grid'] == 64:
            fu = f"{(r['du'] - a['du']) / (r['eu'] - a['du']):+.2f}"
            fv = f"{(r['dv'] - a['dv']) / (r['ev'] - a['dv']):+.2f}"
        sh = (f"eos {r['eos_shift']}" if r['eos_shift'] else '') + (
            f"nu {r['nu_shift']}" if r['nu_shift'] else '')
        say(f"| {r['grid']}² | {r['eos']} | {r['mu']} | {sh or '-'} | {r['x_over_L']:.2f} | "
            f"{100 * r['du']:+.2f} | {100 * r['dv']:+.2f} | {100 * r['dn']:+.2f} | "
            f"{100 * r['eu']:+.2f} | {100 * r['ev']:+.2f} | {100 * r['se']:.2f} | "
            f"{100 * r['dn_meas']:+.2f} | {fu} | {fv} |")
    # error propagation: the md/md shifts, in quadrature
    base = {r['x_over_L']: r for r in rows if key(r) == (64, 'md', 'md', '', '')}
    if base:
        say('\n## md/md: change of du, dv, dn (% of V / %) per +1 sigma of each input, and the '
            'quadrature sum')
        say('| input | ' + ' | '.join(f'du {x}' for x in STATIONS) + ' | ' +
            ' | '.join(f'dv {x}' for x in STATIONS) + ' | ' +
            ' | '.join(f'dn {x}' for x in STATIONS) + ' |')
        say('|---|' + '---|' * 12)
        tot = np.zeros(12)
        for r0 in [r for r in rows if r['grid'] == 64 and (r['eos_shift'] or r['nu_shift'])
                   and r['x_over_L'] == STATIONS[0]]:
            sel = [r for r in rows if key(r) == key(r0)]
            d = np.array([100 * (r[q] - base[r['x_over_L']][q]) for q in ('du', 'dv', 'dn')
                          for r in sel])
            tot += d ** 2
            lab = (f"EOS axis {r0['eos_shift']}" if r0['eos_shift']
                   else f"nu({r0['nu_shift'].split(':')[0]}) +1 se")
            say(f'| {lab} | ' + ' | '.join(f'{x:+.3f}' for x in d) + ' |')
        say('| quadrature | ' + ' | '.join(f'{x:.3f}' for x in np.sqrt(tot)) + ' |')
    return rows


def constitutive_plot(work, rows, png):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    meas = read_measured()
    xs = np.linspace(0.80, 0.98, 73)
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    styles = {('linear', 'const'): ('k', '-'), ('md', 'const'): ('tab:blue', '-'),
              ('linear', 'md'): ('tab:green', '--'), ('md', 'md'): ('tab:red', '-')}
    for n, lw in ((64, 1.6), (128, 0.9)):
        b = load(work, n, BASE_MA, 0.0, DELTA, None)
        for (e, m), (col, ls) in styles.items():
            p = os.path.join(work, const_name(n, e, m) + '.npz')
            if b is None or not os.path.exists(p):
                continue
            s = Solution(p)
            u, v, dn, _ = s.dd(xs)
            u0, v0, _, _ = b.dd(xs)
            lab = f'{n}²: EOS {e}, μ {m}'
            ls = ls if n == 64 else '-.'
            ax[0].plot(xs, 100 * (u - u0), ls, color=col, lw=lw, label=lab)
            ax[1].plot(xs, 100 * (v - v0), ls, color=col, lw=lw, label=lab)
            ax[2].plot(xs, 100 * dn, ls, color=col, lw=lw, label=lab)
    for case, mk in zip(MEASURED[CONST_MA], 'os'):
        rs = sorted(meas[case].items())
        t = np.array([x for x, _ in rs])
        se = np.array([100 * r['se'] for _, r in rs])
        for a, q, e in ((ax[0], 'eu', se), (ax[1], 'ev', se),
                        (ax[2], 'dn', [100 * r['dn_se'] for _, r in rs])):
            a.errorbar(t, [100 * r[q] for _, r in rs], yerr=e, fmt=mk, color='tab:orange',
                       ms=4, mfc='none', capsize=2, label=f'MD: {case}')
    for a, comp in zip(ax[:2], 'uv'):
        a.axhline(0, color='k', lw=0.8)
        a.set_ylabel(f'({comp} − {comp}_inc) / V (%)')
        a.set_title(f'{comp} − {comp}_inc, Ma_T = {CONST_MA}: EOS and μ(ρ) linear/const or MD')
    ax[2].set_ylabel('Δn/n against the centre line y/L = 0.82–0.96 (%)')
    ax[2].set_title('density excess (64²: solid/dashed, 128²: dash-dot)')
    ax[2].set_ylim(0, 30)
    for a in ax:
        a.set_xlabel("x/L = y/L along DD′")
    ax[2].legend(fontsize=6, loc='upper left')
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def constitutive(work):
    def body(say):
        rows = constitutive_outputs(work, say)
        if rows:
            write_csv(rows, os.path.join(HERE, 'constitutive.csv'))
            constitutive_plot(work, rows, os.path.join(HERE, 'constitutive.png'))
    logged(os.path.join(work, 'constitutive.md'), body)


if __name__ == '__main__' and len(sys.argv) > 1 and sys.argv[1] in ('constitutive',
                                                                      'constitutive-figures'):
    ap = argparse.ArgumentParser()
    ap.add_argument('cmd')
    ap.add_argument('--work', default='/tmp/compressible-cavity')
    ap.add_argument('--tol', type=float, default=1e-7)
    ap.add_argument('--grids', default='64,128')
    a = ap.parse_args()
    if a.cmd == 'constitutive':
        run_constitutive(a.work, a.tol, tuple(int(x) for x in a.grids.split(',')))
    constitutive(a.work)
