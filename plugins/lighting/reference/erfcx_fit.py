#!/usr/bin/env python3
"""Coefficients of the scaled complementary error function used by `lighting::diffuse::erfc`
(f64) and `lighting::render` (f32).

For x >= 0, erfcx(x) = exp(x^2) erfc(x) is smooth, 1 at 0 and ~1/(sqrt(pi) x) at infinity. With
u = 1/(1 + x/K) in (0, 1] and v = 2u - 1 in (-1, 1], erfcx(x)/u is fitted by a polynomial in v:
a Chebyshev least-squares fit on 6000 Chebyshev nodes, weighted for relative error, converted to
powers of v for Horner's rule. Prints the coefficients (constant first) and the worst relative
error of erfcx evaluated in the target precision against scipy.special.erfcx over
[0, 10] (200 001 points) and [10, 1e8] (20 001 points, geometric).

    python3 erfcx_fit.py
"""

import numpy as np
from numpy.polynomial import chebyshev as C
from scipy.special import erfcx


def fit(k, degree):
    n = 6000
    theta = np.pi * (np.arange(n) + 0.5) / n
    u = 0.5 * (1 + np.cos(theta))
    u = u[u > 1e-12]
    f = erfcx(k * (1 / u - 1)) / u
    return C.cheb2poly(C.chebfit(2 * u - 1, f, degree, w=1 / f))


def worst(k, coef, dtype):
    xt = np.concatenate([np.linspace(0, 10, 200001), np.geomspace(10, 1e8, 20001)])
    x = xt.astype(dtype)
    u = (dtype(1) / (dtype(1) + x / dtype(k))).astype(dtype)
    v = (dtype(2) * u - dtype(1)).astype(dtype)
    cc = [dtype(c) for c in coef]
    acc = np.full_like(v, cc[-1])
    for c in reversed(cc[:-1]):
        acc = (acc * v + c).astype(dtype)
    approx = (u * acc).astype(np.float64)
    ref = erfcx(xt)
    return np.max(np.abs(approx - ref) / ref)


for name, k, degree, dtype in [("f64", 3.0, 18, np.float64), ("f32", 2.5, 8, np.float32)]:
    coef = fit(k, degree)
    print(f"{name}: K = {k}, degree {degree}, worst relative error {worst(k, coef, dtype):.2e}")
    for c in coef:
        print(f"    {float(c)!r},")
