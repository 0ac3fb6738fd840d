"""asv-style benchmarks of the rigorous LMI proof (robustgain.mu.verified) next to mu_upper_bound.

Cases: the SLICOT AB13MD example (``r1 r1 f2 c1 c1``), seeded random complex matrices with
``n`` complex scalar blocks (``c1 x n``, n = 16, 32, 64) and a mixed real/complex/full case.
The proof runs on the scalings ``mu_upper_bound`` returns, once starting at the solver's
generalised eigenvalue (a raise is needed) and once at the reported bound.

Run with ``asv run`` or directly (CPU time by ``time.process_time`` over many repeats, and wall
time; one BLAS thread recommended: ``OPENBLAS_NUM_THREADS=1``)::

    python -m benchmarks.bench_verified
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import scipy.linalg

from robustgain.mu import mu_upper_bound
from robustgain.mu.verified import prove_upper_bound, proven_lmi_margin
from robustgain.uncertainty import BlockStructure

__all__ = ["CASES", "Proof", "case"]

_EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CASES = ("ab13md", "c1x16", "c1x32", "c1x64", "mixed8")


def case(name: str) -> tuple[np.ndarray, BlockStructure]:
    """``(M, structure)`` of a bench case (seeded)."""
    if name == "ab13md":
        return np.load(_EXAMPLES / "ab13md.npy"), BlockStructure.parse("r1 r1 f2 c1 c1")
    if name.startswith("c1x"):
        n = int(name[3:])
        rng = np.random.default_rng(n)
        M = (rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))) / math.sqrt(2 * n)
        return M, BlockStructure.parse(" ".join(["c1"] * n))
    s = BlockStructure.parse("r1 r2 c1 f2 r1 c1")
    rng = np.random.default_rng(8)
    return rng.standard_normal(s.matrix_shape) + 1j * rng.standard_normal(s.matrix_shape), s


def _boundary(M: np.ndarray, DL: np.ndarray, DR: np.ndarray, G: np.ndarray) -> float:
    X = M.conj().T @ DL @ M + 1j * (G @ M - (G @ M).conj().T)
    return float(scipy.linalg.eigh(0.5 * (X + X.conj().T), DR, eigvals_only=True)[-1])


class Proof:
    """``prove_upper_bound`` from the eigenvalue boundary, and ``proven_lmi_margin`` at the bound."""

    params = (list(CASES),)
    param_names = ("case",)
    timeout = 300

    def setup(self, name: str) -> None:
        self.M, self.s = case(name)
        ub = mu_upper_bound(self.M, self.s)
        sc = ub.scalings
        self.args = (self.M, sc.D_left(), sc.D_right(), sc.G_matrix())
        self.value2 = ub.value**2
        self.lam = _boundary(*self.args)

    def time_mu_upper_bound(self, name: str) -> None:
        mu_upper_bound(self.M, self.s)

    def time_prove_upper_bound(self, name: str) -> None:
        prove_upper_bound(*self.args, self.lam)

    def time_proven_lmi_margin(self, name: str) -> None:
        proven_lmi_margin(*self.args, self.value2)

    def track_relative_raise(self, name: str) -> float:
        return prove_upper_bound(*self.args, self.lam)[0] / self.lam - 1.0


def _per_call(f, seconds: float) -> tuple[float, float]:
    """``(CPU s, wall s)`` per call of ``f``, repeated for about ``seconds`` of CPU time."""
    f()
    n, c0, w0 = 0, time.process_time(), time.perf_counter()
    while True:
        f()
        n += 1
        c = time.process_time() - c0
        if c >= seconds and n >= 3:
            return c / n, (time.perf_counter() - w0) / n


def main(seconds: float = 1.0) -> list[dict[str, float | str]]:
    """Print and return the per-case times (ms) and the raise of ``beta^2`` the proof needed."""
    rows = []
    print(f"{'case':8} {'mu_upper_bound':>22} {'prove_upper_bound':>22} {'share':>6} "
          f"{'proven_lmi_margin':>22} {'share':>6} {'raise':>9}")
    print(f"{'':8} {'CPU ms':>10} {'wall ms':>11} {'CPU ms':>10} {'wall ms':>11} {'CPU':>6} "
          f"{'CPU ms':>10} {'wall ms':>11} {'CPU':>6} {'relative':>9}")
    for name in CASES:
        b = Proof()
        b.setup(name)
        ub = _per_call(lambda b=b, name=name: b.time_mu_upper_bound(name), seconds)
        pr = _per_call(lambda b=b, name=name: b.time_prove_upper_bound(name), seconds)
        mg = _per_call(lambda b=b, name=name: b.time_proven_lmi_margin(name), seconds)
        rise = b.track_relative_raise(name)
        rows.append({"case": name, "mu_upper_bound_cpu_ms": ub[0] * 1e3, "mu_upper_bound_wall_ms": ub[1] * 1e3,
                     "prove_cpu_ms": pr[0] * 1e3, "prove_wall_ms": pr[1] * 1e3,
                     "margin_cpu_ms": mg[0] * 1e3, "margin_wall_ms": mg[1] * 1e3, "raise": rise})
        print(f"{name:8} {ub[0] * 1e3:10.3f} {ub[1] * 1e3:11.3f} {pr[0] * 1e3:10.3f} {pr[1] * 1e3:11.3f} "
              f"{pr[0] / ub[0]:6.1%} {mg[0] * 1e3:10.3f} {mg[1] * 1e3:11.3f} {mg[0] / ub[0]:6.1%} {rise:9.1e}")
    return rows


if __name__ == "__main__":  # pragma: no cover - a quick look without asv
    main()
