"""Shared generators for the identification tests (imported as a plain module)."""

from __future__ import annotations

import numpy as np

from adaptive_hinf.identification import (
    DasguptaHuangIdentifier,
    FogelHuangIdentifier,
    OBEIdentifier,
    OBEOptions,
)

METHODS = ("fh-volume", "fh-trace", "dh")


def make_identifier(method: str, lo: np.ndarray, hi: np.ndarray, **kw: object) -> OBEIdentifier:
    options = OBEOptions(noise_inflation=1e-9)
    if method == "dh":
        return DasguptaHuangIdentifier.from_box(lo, hi, options=options, **kw)
    crit = "volume" if method == "fh-volume" else "trace"
    return FogelHuangIdentifier.from_box(lo, hi, criterion=crit, options=options, **kw)


def random_problem(rng: np.random.Generator, m: int, n: int, *, gamma: float = 0.2,
                   at_bound: bool = False, per_sample: bool = False):
    """θ ~ U[-1,1]^m, φ ~ N(0, I) (with varied scale), noise within its bound."""
    theta = rng.uniform(-1.0, 1.0, m)
    Phi = rng.standard_normal((n, m)) * rng.uniform(0.2, 3.0, (n, 1))
    g = rng.uniform(0.5, 1.5, n) * gamma if per_sample else np.full(n, gamma)
    v = np.where(rng.random(n) < 0.5, -g, g) if at_bound else rng.uniform(-1, 1, n) * g
    return theta, Phi, Phi @ theta + v, g
