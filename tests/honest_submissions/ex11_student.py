"""Exercise 11 written from the README (an honest submission): the horizon rule, Bryson's rule."""

from __future__ import annotations

import math

RATE_RPM_PER_S = 40.0  # Table 2
DT = 0.25  # s


def unwind_samples(n_peak, n_final, rate_per_s, dt):
    if not (isinstance(rate_per_s, int | float) and rate_per_s > 0):
        raise ValueError(f"rate_per_s: expected a rate > 0, got {rate_per_s!r}")
    steps = abs(n_peak - n_final) / (rate_per_s * dt)
    whole = round(steps)
    return int(whole) if abs(steps - whole) < 1e-9 else math.ceil(steps)


def design():
    # the paper's Np = 40 loop peaks near 1500 RPM; 1 m/s needs about 800 RPM
    Np = unwind_samples(1500.0, 800.0, RATE_RPM_PER_S, DT) + 6  # 70 + 6 = 76 samples, 19 s
    deg = math.pi / 180.0
    # Bryson: 1 / (largest acceptable value)^2
    Q = {
        "u": 1.0 / 0.01**2,  # the 1 % band
        "w": 1.0 / 0.05**2,
        "theta": 1.0 / (6.0 * deg) ** 2,
        "q": 1.0 / (3.0 * deg) ** 2,
    }
    R = {"n": 1.0 / 10.0**2, "delta_s": 1.0 / (1.0 * deg) ** 2}  # one rate-limited move
    return {"Np": Np, "Nc": 8, "Q": Q, "R": R, "P": "Q"}
