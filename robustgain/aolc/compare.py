"""Nominal versus robust gain on sampled uncertain plants (the seed's Figs. 2, 3, 5 and 6).

Every sampled plant is re-simulated with each gain; a sample that violates a
certified bound (rate or performance ratio) is a bug and raises
:class:`CertificateViolation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from robustgain.aolc.analysis import GainCertificate
from robustgain.aolc.blocks import worst_ratio
from robustgain.aolc.simulate import AdaptationHistory, simulate_adaptation
from robustgain.aolc.spec import ConvergentSpec
from robustgain.errors import InputError, RobustGainError
from robustgain.lft import UncertainLFT
from robustgain.progress import progress as _progress

__all__ = ["CertificateViolation", "Comparison", "check_plants", "compare_gains", "grid_deltas", "monte_carlo_check"]

#: relative slack allowed between a certified bound and a simulated value (rounding only)
_SLACK = 1e-7


class CertificateViolation(RobustGainError, AssertionError):
    """A sampled plant violates a certified bound: a bug in robustgain, never expected."""


@dataclass(frozen=True)
class Comparison:
    """Histories and summaries per gain on the same sampled plants.

    ``worst[name]`` is the index of the plant shown as the worst case: a diverging plant if
    there is one, otherwise the plant with the largest worst-case ``J_n / J_opt``.
    """

    names: tuple[str, ...]
    histories: dict[str, AdaptationHistory]
    parameters: dict[str, np.ndarray]
    seed: int | None
    worst: dict[str, int]

    def summary(self) -> dict[str, dict[str, Any]]:
        """Worst cases per gain, each saying which plants it counts.

        ``worst_*_all`` are over **all** sampled plants: ``inf`` as soon as one plant diverges
        (``rho(I + A T) >= 1``: no steady state, so no finite ratio or rate). The
        ``worst_steady_ratio`` and ``worst_observed_rate`` of
        :meth:`AdaptationHistory.to_dict` count the converging plants only (``None`` if
        none converges); ``diverged`` is the number of diverging plants.
        """
        return {k: _summary(h) for k, h in self.histories.items()}

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"seed": self.seed, "gains": {}}
        for k, h in self.histories.items():
            i = self.worst[k]
            out["gains"][k] = {**_summary(h), "worst_sample": {
                name: float(np.real(v[i])) for name, v in self.parameters.items()}}
        return out


def _summary(h: AdaptationHistory) -> dict[str, Any]:
    """:meth:`AdaptationHistory.to_dict` plus the worst cases over all plants (diverging ones as ``inf``)."""
    d = h.to_dict()
    diverged = int(np.count_nonzero(h.diverged))
    return {**d, "diverged": diverged,
            "worst_steady_ratio_all": math.inf if diverged else d["worst_steady_ratio"],
            "worst_observed_rate_all": math.inf if diverged else d["worst_observed_rate"]}


def grid_deltas(spec: ConvergentSpec, n: int) -> np.ndarray:
    """``n`` plants with the single real parameter evenly spaced over its range (seed Fig. 3)."""
    s = spec.lft.structure
    if len(s) != 1 or s.blocks[0].kind != "real":
        raise InputError("--grid needs a spec with exactly one uncertain real parameter")
    return np.stack([s.assemble([d]) for d in np.linspace(-1.0, 1.0, n)])


def compare_gains(
    spec: ConvergentSpec,
    gains: dict[str, np.ndarray],
    *,
    samples: int = 1000,
    seed: int | None = 0,
    cycles: int = 40,
    grid: bool = False,
    certificates: dict[str, GainCertificate] | None = None,
    progress: bool | None = None,
) -> Comparison:
    """Simulate every gain on the same sampled plants.

    Parameters
    ----------
    spec : ConvergentSpec
    gains : dict of name to gain
    samples : int
        Number of plants.
    seed : int
        Seed of the ``numpy.random.Generator`` that draws them.
    cycles : int
        Adaptation cycles.
    grid : bool
        Evenly spaced plants instead of random ones (one real parameter only).
    certificates : dict of name to GainCertificate, optional
        Bounds to check every sample against.
    progress : bool, optional
        Progress bar on standard error.
    """
    if samples < 1:
        raise InputError(f"--samples: expected an integer >= 1, got {samples}")
    if cycles < 1:
        raise InputError(f"--cycles: expected an integer >= 1, got {cycles}")
    if seed is not None and seed < 0:
        raise InputError(f"--seed: expected an integer >= 0, got {seed}")
    rng = np.random.default_rng(seed)
    if grid:
        deltas = grid_deltas(spec, samples)
    else:
        chunk = max(1, math.ceil(samples / 20))
        parts = []
        for start in _progress(range(0, samples, chunk), total=math.ceil(samples / chunk),
                               desc="sampling plants", enabled=progress):
            parts.append(spec.lft.sample_deltas(rng, min(chunk, samples - start)))
        deltas = np.concatenate(parts)
    T = spec.lft.upper(deltas)
    X0 = spec.uncontrolled_vibration(deltas)
    if X0 is None:
        n = spec.lft.shape[0]
        X0 = rng.standard_normal((samples, n)) + 1j * rng.standard_normal((samples, n))
    hist = {name: simulate_adaptation(T, A, X0, cycles) for name, A in gains.items()}
    worst = {}
    for name, h in hist.items():
        score = np.where(h.diverged, np.inf, h.worst_steady_ratio)
        worst[name] = int(np.argmax(np.where(np.isfinite(score), score, 1e300)))
    cmp = Comparison(tuple(gains), hist, spec.lft.parameter_values(deltas), seed, worst)
    for name, cert in (certificates or {}).items():
        _check(cert, hist[name].contraction, hist[name].worst_steady_ratio, f"of gain '{name}'", seed)
    return cmp


def _check(cert: GainCertificate, contraction: np.ndarray, ratio: np.ndarray, what: str, seed: int | None) -> None:
    """Raise :class:`CertificateViolation` if a sample exceeds a certified bound (beyond rounding)."""
    for label, values, bound in (("contracts by", contraction, cert.convergence_rate),
                                 ("has J_n/J_opt =", ratio, cert.performance_ratio)):
        i = int(np.argmax(values))
        if math.isfinite(bound) and values[i] > bound * (1 + _SLACK):
            raise CertificateViolation(
                f"BUG: sample {i} {what} {label} {values[i]:.6g} > certified {bound:.6g} (seed {seed}); "
                "please report this with the spec")


def monte_carlo_check(
    g: UncertainLFT, A: np.ndarray, cert: GainCertificate, *, samples: int = 2000, seed: int = 0
) -> dict[str, Any]:
    """Check a certificate on sampled plants: every sample's rate and worst-case ratio lie below it.

    Returns the sampled worst cases; raises :class:`CertificateViolation` (a bug) otherwise.
    """
    rng = np.random.default_rng(seed)
    return check_plants(g.upper(g.sample_deltas(rng, samples)), A, cert, what="of the sampled plants", seed=seed)


def check_plants(T: np.ndarray, A: np.ndarray, cert: GainCertificate, *, what: str = "of the plants",
                 seed: int | None = None) -> dict[str, Any]:
    """Check a certificate on a stack of plants ``T`` (rate and worst-case ratio below it).

    Returns the worst cases; raises :class:`CertificateViolation` (a bug) otherwise.
    """
    samples = T.shape[0]
    m = A.shape[0]
    E = np.eye(m) + A @ T
    contraction = np.linalg.norm(E, ord=2, axis=(-2, -1))
    rho = np.max(np.abs(np.linalg.eigvals(E)), axis=-1)
    stable = rho < 1.0
    ratio = np.full(samples, np.inf)
    if stable.any():
        ratio[stable] = worst_ratio(T[stable], A)
    _check(cert, contraction, ratio, what, seed)
    return {"samples": samples, "seed": seed, "fraction_diverged": float(np.mean(~stable)),
            "worst_contraction": float(contraction.max()),
            "worst_ratio": float(ratio[stable].max()) if stable.any() else None}
