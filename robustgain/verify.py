"""Monte-Carlo verification harness of the AAC and FS-LQ families (sampled physical parameters).

A family supplies a function that evaluates one sampled plant and returns named
metrics (floats); the harness draws the samples from the uncertain parameters
with an explicit seed, shows a progress bar, and summarises. Families with a
vectorised evaluator pass ``batch=True`` and receive all samples at once.

Convergent control (:mod:`robustgain.aolc`) does not use it: its plants are the
members of an uncertain LFT, sampled as the normalised ``Delta`` of the LFT's block
structure (:meth:`robustgain.lft.UncertainLFT.sample_deltas`), which also has complex
discs and full complex blocks (measured influence coefficients, speed-band error blocks)
that are no :class:`~robustgain.uncertainty.RealParameter`. Its harness,
:mod:`robustgain.aolc.compare`, re-simulates a whole stack of plants at once and checks
every sample against the certified bounds.

Examples
--------
>>> from robustgain.uncertainty import RealParameter
>>> k = RealParameter.percent("k", 1.0, 50)
>>> res = monte_carlo(lambda p: {"gain": 2 * p["k"]}, [k], n=100, seed=0, progress=False)
>>> res.n, bool(res.metrics["gain"].max() <= 3.0), bool(res.metrics["gain"].min() >= 1.0)
(100, True, True)
>>> bool(res.worst("gain")["k"] == res.samples["k"][res.metrics["gain"].argmax()])
True
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from robustgain.errors import InputError
from robustgain.progress import progress as _progress
from robustgain.uncertainty import RealParameter

__all__ = ["MonteCarloResult", "evenly_spaced", "monte_carlo", "sample_parameters"]


def sample_parameters(
    params: Sequence[RealParameter], n: int, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """``n`` samples of every parameter, uniform on its range (SI values)."""
    if n < 1:
        raise InputError(f"samples: expected an integer >= 1, got {n}")
    return {p.name: p.sample(rng, n) for p in params}


def evenly_spaced(param: RealParameter, n: int) -> dict[str, np.ndarray]:
    """``n`` values of one parameter evenly spaced over its range (seed 002, Fig. 3)."""
    if n < 1:
        raise InputError(f"samples: expected an integer >= 1, got {n}")
    return {param.name: np.linspace(param.lo, param.hi, n)}


@dataclass(frozen=True)
class MonteCarloResult:
    """Samples and the metrics evaluated on them.

    Attributes
    ----------
    samples : dict of str to ndarray
        Parameter values, each of shape ``(n,)``.
    metrics : dict of str to ndarray
        Metric values, each of shape ``(n,)`` (or ``(n, ...)`` for histories).
    seed : int or None
        Seed of the generator that drew the samples.
    """

    samples: dict[str, np.ndarray]
    metrics: dict[str, np.ndarray]
    seed: int | None

    @property
    def n(self) -> int:
        return len(next(iter(self.samples.values()))) if self.samples else len(
            next(iter(self.metrics.values()))
        )

    def worst(self, metric: str, largest: bool = True) -> dict[str, float]:
        """Parameter values of the sample with the largest (or smallest) ``metric``."""
        vals = np.asarray(self.metrics[metric], dtype=float)
        i = int(np.nanargmax(vals) if largest else np.nanargmin(vals))
        return {name: float(v[i]) for name, v in self.samples.items()}

    def fraction(self, mask_metric: str) -> float:
        """Fraction of samples where a boolean metric is true."""
        return float(np.mean(np.asarray(self.metrics[mask_metric], dtype=bool)))

    def summary(self) -> dict[str, dict[str, float]]:
        """Min, max, mean of every scalar metric."""
        out = {}
        for name, v in self.metrics.items():
            v = np.asarray(v, dtype=float)
            if v.ndim == 1:
                out[name] = {"min": float(np.nanmin(v)), "max": float(np.nanmax(v)),
                             "mean": float(np.nanmean(v))}
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"n": self.n, "seed": self.seed, "summary": self.summary(),
                "samples": self.samples}


def monte_carlo(
    evaluate: Callable[[Mapping[str, Any]], Mapping[str, Any]],
    params: Sequence[RealParameter] = (),
    n: int = 100,
    seed: int | None = 0,
    *,
    samples: Mapping[str, np.ndarray] | None = None,
    batch: bool = False,
    progress: bool | None = None,
    desc: str = "sampling",
) -> MonteCarloResult:
    """Evaluate ``evaluate`` on sampled plants.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(sample) -> {metric: value}``. With ``batch=False`` it receives one
        sample (floats); with ``batch=True`` all samples (arrays) and must return arrays.
    params : sequence of RealParameter
        Parameters to sample uniformly on their ranges (ignored if ``samples`` is given).
    n : int
        Number of samples.
    seed : int or None
        Seed of the ``numpy.random.Generator``.
    samples : mapping, optional
        Explicit samples (e.g. :func:`evenly_spaced`), instead of random ones.
    batch : bool
        Call ``evaluate`` once on all samples (vectorised evaluators).
    progress : bool, optional
        Show a progress bar (default: when standard error is a terminal).
    desc : str
        Label of the progress bar.

    Returns
    -------
    MonteCarloResult
    """
    if samples is None:
        samples = sample_parameters(params, n, np.random.default_rng(seed))
    samples = {k: np.asarray(v) for k, v in samples.items()}
    count = len(next(iter(samples.values()))) if samples else n
    if count < 1:  # no sample: the summary and worst() would have nothing to look at
        raise InputError(f"samples: expected at least one sample, got {count}")
    if batch:
        metrics = {k: np.asarray(v) for k, v in evaluate(samples).items()}
        return MonteCarloResult(dict(samples), metrics, seed)
    rows: list[Mapping[str, Any]] = []
    for i in _progress(range(count), total=count, desc=desc, enabled=progress):
        rows.append(evaluate({k: v[i] for k, v in samples.items()}))
    keys = list(rows[0]) if rows else []
    metrics = {k: np.asarray([r[k] for r in rows]) for k in keys}
    return MonteCarloResult(dict(samples), metrics, seed)
