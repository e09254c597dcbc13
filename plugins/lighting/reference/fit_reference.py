#!/usr/bin/env python3
"""The paper's light fit, in Python/SciPy: the reference the Rust fit is measured against.

Same model, same samples, same starts as `lighting::fit` (see the crate docs for the equations):
the Rust side writes the samples, candidates and bounds with
`vispi fit-lights BUNDLE --export-samples samples.json`, and this script fits them with
`scipy.optimize.least_squares(method="trf", bounds=..., jac="2-point")`, the paper's solver with a
finite-difference Jacobian. Lights are added one at a time; each stage scores the candidates by
the linearised gain of a light there, runs the best `starts` of them (at least
`start_separation_m` apart) for `start_iterations` function evaluations on the new light, the
colours and the ambient, then refines the best with every parameter free, with SciPy's defaults
(ftol = xtol = gtol = 1e-8, max_nfev = 100 x parameters) as the paper ran it, or at most
`--max-nfev` function evaluations where a benchmark needs a cap (it says so).

    python3 fit_reference.py samples.json result.json [--lights N] [--max-nfev N]

`result.json` gets, per stage, the lights, the solver's seconds, the sample RMSE (sRGB), the number
of function and Jacobian evaluations, SciPy's status and the parameter vector (the Rust layout),
so the Rust benchmark can render it and measure it exactly like its own fit.
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from scipy.optimize import least_squares
from scipy.special import erfc

# Tokuyoshi et al. 2024, supplementary listing 7 (as in plugins/lighting/src/diffuse.rs).
T_A = 2.7360831611272558
T_B = 17.021297781741875
T_C = 4.010082672851042
T_D = 15.21915626314721
T_E = 76.08789627236074
INV_SQRT_PI = 0.5641895835477563
LAMBDA_MAX = 1e15
SERIES_TERMS = 24
LIGHT_PARAMS = 10
SH_C = [0.2820947917738781, 0.4886025119029199, 1.0925484305920792, 0.3153915652525200,
        0.5462742152960396]


def exp_ratio(y):
    """(1 - e^-y)/y, 1 at 0."""
    y = np.asarray(y, dtype=float)
    out = np.ones_like(y)
    nz = y != 0
    out[nz] = -np.expm1(-y[nz]) / y[nz]
    return out


def expm1_over_x(y):
    y = np.asarray(y, dtype=float)
    out = np.ones_like(y)
    nz = y != 0
    out[nz] = np.expm1(y[nz]) / y[nz]
    return out


def upper_lower(lam):
    """U(lambda) and M(lambda) = (E - e^-lambda)/lambda, series at or below 1."""
    u = np.empty_like(lam)
    m = np.empty_like(lam)
    small = lam <= 1.0
    ls = lam[small]
    us = np.zeros_like(ls)
    ms = np.zeros_like(ls)
    power = np.ones_like(ls)
    fact = 2.0
    for k in range(SERIES_TERMS):
        us += power / fact
        ms += power * (k + 1) / fact
        power = power * -ls
        fact *= k + 3
    u[small] = us
    m[small] = ms
    lb = lam[~small]
    e = exp_ratio(lb)
    u[~small] = (1.0 - e) / lb
    m[~small] = (e - np.exp(-lb)) / lb
    return u, m


def clamped_cosine(mu, lam):
    lam = np.clip(np.nan_to_num(lam, nan=0.0), 0.0, LAMBDA_MAX)
    mu = np.clip(np.nan_to_num(mu, nan=0.0), -1.0, 1.0)
    u, m = upper_lower(lam)
    l = np.exp(-lam) * m
    p = (lam + T_A) * lam + T_B
    q = ((lam + T_C) * lam + T_D) * lam + T_E
    t = lam * np.sqrt(0.5 * p / q)
    y = t * t * (mu * mu - 1.0)
    gauss = np.exp(-t * t * mu * mu)
    s = 0.5 * (mu * erfc(-t * mu) + erfc(t)) - 0.5 * INV_SQRT_PI * gauss * t * (mu * mu - 1.0) * expm1_over_x(y)
    s = np.clip(s, 0.0, 1.0)
    return (l + s * (u - l)) / (2.0 * exp_ratio(2.0 * lam))


def light_value(pos, k, decay, points, normals, r0):
    l = pos[None, :] - points
    q = np.einsum("ij,ij->i", l, l)
    d = np.sqrt(q)
    inv_d = np.where(d > 1e-150, 1.0 / np.maximum(d, 1e-300), 0.0)
    omega = l * inv_d[:, None]
    mu = np.einsum("ij,ij->i", normals, omega)
    r2 = r0 * r0
    qr = q + r2
    s = q / qr
    e = np.exp(-s * (np.linalg.norm(k) + omega @ k))
    a = qr ** (-0.5 * decay)
    return e * a * clamped_cosine(mu, 2.0 * q / r2)


def sh2_basis(n):
    x, y, z = n[:, 0], n[:, 1], n[:, 2]
    c0, c1, c2, c3, c4 = SH_C
    return np.stack([np.full_like(x, c0), c1 * y, c1 * z, c1 * x, c2 * x * y, c2 * y * z,
                     c3 * (3 * z * z - 1), c2 * x * z, c4 * (x * x - y * y)], axis=1)


def srgb_encode(x):
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(np.maximum(x, 0.0031308), 1 / 2.4) - 0.055)


def srgb_decode(x):
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


class Model:
    def __init__(self, data):
        s = np.asarray(data["samples"], dtype=float)
        self.points, self.normals, self.albedo, self.target = s[:, 0:3], s[:, 3:6], s[:, 6:9], s[:, 9:12]
        self.r0 = data["light_radius_m"]
        self.sh = data["ambient"] == "sh2"
        self.nb = 9 if self.sh else 1
        self.basis = sh2_basis(self.normals) if self.sh else np.ones((len(s), 1))

    def irradiance(self, x, lights):
        irr = np.zeros_like(self.target)
        for i in range(lights):
            b = i * LIGHT_PARAMS
            g = light_value(x[b + 3:b + 6], x[b + 6:b + 9], x[b + 9], self.points, self.normals, self.r0)
            irr += g[:, None] * x[b:b + 3][None, :]
        off = lights * LIGHT_PARAMS
        amb = x[off:off + 3 * self.nb].reshape(3, self.nb)
        irr += self.basis @ amb.T
        return irr

    def residuals(self, x, lights):
        return (srgb_encode(self.albedo * self.irradiance(x, lights)) - self.target).ravel()


def bounds(data, lights, nb):
    lo, hi = [], []
    for _ in range(lights):
        lo += [0.0] * 3 + list(data["bounds_min"]) + [-data["emission_max"]] * 3 + [0.0]
        hi += [data["colour_max"]] * 3 + list(data["bounds_max"]) + [data["emission_max"]] * 3 + [data["decay_max"]]
    for _ in range(3):
        for b in range(nb):
            lo.append(0.0 if b == 0 else -data["colour_max"])
            hi.append(data["colour_max"])
    return np.array(lo), np.array(hi)


def choose_starts(model, data, x, lights, starts):
    irr = model.irradiance(x, lights)
    lin = model.albedo * irr
    enc = srgb_encode(lin)
    r = enc - model.target
    denc = np.where(lin <= 0.0031308, 12.92, 1.055 / 2.4 * np.power(np.maximum(lin, 0.0031308), 1 / 2.4) / np.maximum(lin, 1e-300))
    w = denc * model.albedo
    lo, hi = np.array(data["bounds_min"]), np.array(data["bounds_max"])
    scored = []
    for ci, c in enumerate(data["candidates"]):
        point, normal = np.array(c[0:3]), np.array(c[3:6])
        p = np.clip(point + normal * data["start_offset_m"], lo, hi)
        k = normal * data["start_sharpness"]
        light = np.concatenate([[0.0, 0.0, 0.0], p, k, [data["decay_start"]]])
        g = light_value(p, k, data["decay_start"], model.points, model.normals, model.r0)
        num = np.sum(r * w * g[:, None], axis=0)
        den = np.sum((w * g[:, None]) ** 2, axis=0)
        gain = 0.0
        for j in range(3):
            if den[j] > 0 and num[j] < 0:
                light[j] = min(-num[j] / den[j], data["colour_max"])
                gain += num[j] ** 2 / den[j]
        scored.append((gain, ci, light))
    scored.sort(key=lambda s: (-s[0], s[1]))
    chosen = []
    for _, _, light in scored:
        if all(np.linalg.norm(o[3:6] - light[3:6]) >= data["start_separation_m"] for o in chosen):
            chosen.append(light)
            if len(chosen) == starts:
                break
    return chosen


def fit(data, max_lights, max_nfev=None):
    model = Model(data)
    nb = model.nb
    n = len(model.target)
    lin = srgb_decode(model.target) / np.maximum(model.albedo, 0.02)
    mean = lin.mean(axis=0)
    dc = SH_C[0] if model.sh else 1.0
    x = np.zeros(3 * nb)
    for j in range(3):
        x[j * nb] = mean[j] / dc
    lo, hi = bounds(data, 0, nb)
    sol = least_squares(model.residuals, np.clip(x, lo, hi), bounds=(lo, hi), method="trf",
                        jac="2-point", args=(0,))
    x = sol.x
    stages = []
    for lights in range(1, max_lights + 1):
        started = time.perf_counter()
        starts = choose_starts(model, data, x, lights - 1, data["starts"])
        if not starts:
            break
        lo, hi = bounds(data, lights, nb)
        prev = (lights - 1) * LIGHT_PARAMS
        nfev = njev = 0
        best = None
        for light in starts:
            x0 = np.clip(np.concatenate([x[:prev], light, x[prev:]]), lo, hi)
            active = np.zeros(len(x0), dtype=bool)
            active[prev:prev + LIGHT_PARAMS] = True
            active[: lights * LIGHT_PARAMS][np.arange(lights * LIGHT_PARAMS) % LIGHT_PARAMS < 3] = True
            active[lights * LIGHT_PARAMS:] = True

            def sub_residuals(z, x0=x0, active=active):
                full = x0.copy()
                full[active] = z
                return model.residuals(full, lights)

            s = least_squares(sub_residuals, x0[active], bounds=(lo[active], hi[active]), method="trf",
                              jac="2-point", max_nfev=data["start_iterations"])
            nfev += s.nfev
            njev += s.njev or 0
            full = x0.copy()
            full[active] = s.x
            cost = 0.5 * np.sum(s.fun ** 2)
            if best is None or cost < best[0]:
                best = (cost, full)
        # The paper's solver: SciPy's defaults (ftol = xtol = gtol = 1e-8, max_nfev = 100 × n for
        # trf) unless a cap is asked for (the benchmark caps the large sweep cells, and says so).
        sol = least_squares(model.residuals, best[1], bounds=(lo, hi), method="trf", jac="2-point",
                            args=(lights,), max_nfev=max_nfev)
        nfev += sol.nfev
        njev += sol.njev or 0
        seconds = time.perf_counter() - started
        rmse = math.sqrt(np.mean(sol.fun ** 2))
        stages.append({"lights": lights, "seconds": seconds, "sample_rmse": rmse, "nfev": nfev,
                       "njev": njev, "status": int(sol.status), "params": sol.x.tolist()})
        x = sol.x
    return stages


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("samples")
    parser.add_argument("result")
    parser.add_argument("--lights", type=int, default=None, help="lights to fit (default: the file's max_lights)")
    parser.add_argument("--max-nfev", type=int, default=None,
                        help="cap on the refinement's function evaluations (default: SciPy's, 100 × parameters)")
    args = parser.parse_args()
    with open(args.samples) as f:
        data = json.load(f)
    stages = fit(data, args.lights or data["max_lights"], args.max_nfev)
    with open(args.result, "w") as f:
        json.dump({"stages": stages, "samples": len(data["samples"])}, f)
    for s in stages:
        print(f"{s['lights']} lights: {s['seconds']:.3f} s, rmse {s['sample_rmse']:.4f}, nfev {s['nfev']}, "
              f"njev {s['njev']}, status {s['status']}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
