"""Lower bound of the mixed structured singular value (power iteration and local refinement).

``mu(M) = 1 / min{ sigma_max(Delta) : Delta in the structure, det(I - M Delta) = 0 }``
(0 if no structured ``Delta`` makes ``I - M Delta`` singular). Any structured
``Delta`` with ``det(I - M Delta) = 0`` therefore proves ``mu(M) >= 1 / sigma_max(Delta)``.
:func:`mu_lower_bound` searches for such a ``Delta`` and returns it together with
the bound; the bound is only as good as the search (mu is NP-hard). Before it is
returned it is either proved, rounding errors included (``proof = "enclosed"``), or
checked in floating point with its first-order error taken off
(``proof = "floating-point"``); see *Verification* below.

Method
------
Equivalently ``mu(M) = max { rho_R(M Q) : Q in the unit structured ball }``, where
``rho_R`` is the largest real non-negative eigenvalue (Young and Doyle 1990).
Extreme points suffice: real scalars in ``[-1, 1]``, complex scalars on the unit
circle, full blocks of rank one ``u v^H`` with unit vectors.

1. *Power iteration* (Packard, Fan and Doyle 1988; Young and Doyle 1990). With
   vectors ``b, w`` (length ``P``) and ``a, z`` (length ``Q``) it iterates
   ``a ~ M b``, ``w ~ M^H z``, ``b = Q a``, ``z = Q^H w``, where each block of ``Q``
   aligns ``a_i`` with ``w_i``: ``Q_i = w_i a_i^H / (|w_i| |a_i|)`` for a full block,
   ``q_i = a_i^H w_i / |a_i^H w_i|`` for a complex scalar and the real part of that
   phase (a number in ``[-1, 1]``) for a real scalar. A fixed point satisfies the
   first-order conditions of the maximisation; ``beta a = M Q a`` then gives
   ``rho(M Q) >= beta``. It runs from ``restarts`` random starts.
2. *Local refinement* from the best candidates, with analytic eigenvalue gradients
   ``d lambda = y^H M dQ x / (y^H x)`` over the parameters of the extreme points.
   Without real blocks BFGS maximises ``|lambda_max(M Q)|`` (a common phase of all
   blocks then makes it real and positive). With real blocks (``delta = sin(s)``) a
   projected-gradient ascent maximises ``Re lambda`` on ``arg lambda = 0``, each step
   followed by minimum-norm Newton steps back to ``arg lambda = 0`` (constraining
   ``Im lambda`` instead would let the search collapse to ``lambda = 0``). Because at
   the optimum the critical eigenvalue need not be the leading one, the search also
   starts from random extreme points following their first few eigenvalues; short
   runs screen the starts and the best ones are run to convergence.
3. *Balancing.* The search runs on ``Mb = L M L^-1`` with ``L`` block-scalar powers of
   two from Osborne sweeps: ``L`` commutes with every ``Delta`` of the structure, so
   ``det(I - Mb Delta) = det(I - M Delta)`` for every ``Delta`` (the similarity is exact
   in floating point) and badly scaled ``M`` lose nothing.
4. *Verification.* A candidate ``Q`` with eigenvalue ``lambda`` of ``Mb Q`` gives
   ``Delta* = Q / lambda`` (a member of the structure; real blocks stay real because
   ``lambda`` must then be real). Every result says how it is backed (``proof``):

   ``"enclosed"``
       proved: an a-priori-bounded Newton-Kantorovich argument
       (:func:`robustgain.mu.verified.eigenvalue_enclosure`) shows that the exact
       ``Mb Q`` has an eigenvalue ``lambda`` with ``|lambda - lambda~| <= rho`` (a real one,
       in real arithmetic, when ``M`` and ``Q`` are real), so ``Q / lambda`` is a
       structured ``Delta`` with ``det(I - M Delta) = 0`` and
       ``||Delta|| <= ||Q|| / (|lambda~| - rho) = 1 / value``. Used for structures without
       real blocks and for real ``M`` with real-valued ``Q``.
   ``"floating-point"``
       ``I - Mb Delta*`` is singular to working precision
       (``sigma_min / (1 + ||Mb|| ||Delta*||) <= 1e-10`` and ``sigma_min <= 1e-8``) and the
       value is reduced by the first-order forward error ``kappa ||E||`` of the eigenvalue
       (``kappa`` its condition number, ``||E|| <~ 8 m u ||Mb Q||`` LAPACK's backward error),
       which must be below ``1e-4 |lambda|``. With real blocks the eigenvalue must be real
       to within that error and ``64 m u |lambda|``: a backward error that only a complex
       perturbation could absorb (``M = [[1 + 1e-12 j]]``, ``"r1"``, where ``mu = 0``) is
       refused. Without real blocks, an ill-conditioned (nearly defective) eigenvalue is
       replaced by the mean of its cluster (eigenvalues within ``1e-2 |lambda|``), which is
       well conditioned and not above the modulus of some eigenvalue of the cluster (a
       complex scaling of ``Q`` reaches it); the residual test is then skipped.
   ``"none"``
       nothing was found (``value = 0``).

   The reported value is never above ``sigma_max(M)``. The enclosed candidate is reported
   unless a floating-point one is larger by more than ``1e-8`` (relative).

Real-only structures are discontinuous problems: for a complex ``M`` a real
eigenvalue of ``M Q`` is not generic and mu may be 0. No complex perturbation of the
real blocks is used, so what is reported is a real ``Delta*``; if none is found
the result is 0 with ``delta = None``.

References
----------
.. [1] A. Packard, M. K. H. Fan, J. C. Doyle, "A power method for the structured
   singular value", Proc. 27th IEEE Conference on Decision and Control, 1988.
.. [2] P. M. Young, J. C. Doyle, "Computation of mu with real and complex
   uncertainties", Proc. 29th IEEE Conference on Decision and Control, 1990.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from robustgain.errors import StructureError
from robustgain.files import complex_to_json, to_jsonable
from robustgain.mu._balance import osborne_balance
from robustgain.mu.verified import eigenvalue_enclosure
from robustgain.threads import with_single_blas_thread
from robustgain.uncertainty import BlockStructure

__all__ = ["MuLowerBound", "mu_lower_bound"]

#: Verification threshold on ``sigma_min(I - M Delta) / (1 + ||M|| ||Delta||)``.
RESIDUAL_TOL = 1e-10
#: ... and on ``sigma_min(I - M Delta)`` itself. Without it a huge ``Delta`` with
#: ``M Delta`` nearly singular would pass the relative test without being close to
#: a destabilising perturbation (the test then only says ``I - M Delta`` is small
#: compared with ``||M Delta||``).
ABS_RESIDUAL_TOL = 1e-8
_TINY = 1e-300
_U = 2.0**-53
_SCREEN_ITER = 8  # ascent iterations of the first stage (real blocks)
_FULL_RUNS = 2  # runs continued to convergence (real blocks)
_SMALL = 8  # structures up to this size get extra random starts (they are cheap)


@dataclass(frozen=True)
class MuLowerBound:
    """A verified lower bound of mu and the perturbation that proves it.

    Attributes
    ----------
    value : float
        A lower bound of ``mu(M)``, at most ``1 / sigma_max(delta)``; 0.0 means that no
        destabilising perturbation was found (not that mu is 0, except where
        mu is known to be 0). How it is backed: ``proof``.
    delta : numpy.ndarray or None
        ``Delta*`` (``P x Q``, complex) in the structure (real blocks real) with
        ``I - M Delta*`` singular to working precision (for ``"enclosed"``: an exact
        eigenvalue of ``M Delta*`` lies within the proven radius of 1); ``None`` when
        ``value == 0``.
    residual : float
        ``sigma_min(I - M Delta*) / (1 + ||M|| ||Delta*||)`` (0.0 when ``delta`` is None).
    iterations : int
        Power iterations plus refinement iterations, summed over restarts.
    restarts : int
        Number of power-iteration starts used.
    time : float
        Wall-clock time in seconds.
    proof : {"enclosed", "floating-point", "none"}
        ``"enclosed"``: proved, rounding errors included; ``"floating-point"``: checked in
        floating point with its first-order error accounted for; ``"none"``: ``value == 0``
        (see the module docstring).
    """

    value: float
    delta: np.ndarray | None
    residual: float
    iterations: int
    restarts: int
    time: float
    proof: str = "none"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (complex ``delta`` as ``{"real": ..., "imag": ...}``)."""
        return to_jsonable(
            {
                "value": self.value,
                "delta": None if self.delta is None else complex_to_json(self.delta),
                "residual": self.residual,
                "iterations": self.iterations,
                "restarts": self.restarts,
                "time": self.time,
                "proof": self.proof,
            }
        )


# --------------------------------------------------------------------------- helpers
class _Layout:
    """Block geometry, the assembly of ``Q`` and the parameters of its extreme points."""

    def __init__(self, structure: BlockStructure) -> None:
        self.s = structure
        self.blocks = structure.blocks
        self.rows = structure.row_slices()  # rows of Delta (entries of b, w)
        self.cols = structure.col_slices()  # cols of Delta (entries of a, z)
        self.shape = structure.delta_shape
        self.has_real = structure.has_real
        self.has_complex = any(b.kind != "real" for b in self.blocks)
        # parameter slices: real -> t; complex -> theta; full -> (Re u, Im u, Re v, Im v)
        self.params: list[slice] = []
        n = 0
        for b in self.blocks:
            k = 1 if b.is_scalar else 2 * (b.rows + b.cols)
            self.params.append(slice(n, n + k))
            n += k
        self.nparams = n

    def assemble(self, values: list[Any]) -> np.ndarray:
        Q = np.zeros(self.shape, dtype=complex)
        for b, rs, cs, v in zip(self.blocks, self.rows, self.cols, values):
            if b.is_scalar:
                Q[rs, cs] = v * np.eye(b.rows)
            else:
                Q[rs, cs] = v
        return Q

    def align(self, a: np.ndarray, w: np.ndarray) -> list[Any]:
        """Block values of ``Q`` that align ``Q a`` with ``w`` (power-iteration step)."""
        vals: list[Any] = []
        for b, rs, cs in zip(self.blocks, self.rows, self.cols):
            ai, wi = a[cs], w[rs]
            if b.kind == "full":
                na, nw = np.linalg.norm(ai), np.linalg.norm(wi)
                if na < _TINY or nw < _TINY:
                    X = np.zeros((b.rows, b.cols), dtype=complex)
                    X[0, 0] = 1.0
                    vals.append(X)
                else:
                    vals.append(np.outer(wi / nw, (ai / na).conj()))
            else:
                s = np.vdot(ai, wi)
                phase = s / abs(s) if abs(s) > _TINY else 1.0 + 0j
                vals.append(float(phase.real) if b.kind == "real" else complex(phase))
        return vals

    def to_params(self, values: list[Any]) -> np.ndarray:
        x = np.zeros(self.nparams)
        for b, ps, v in zip(self.blocks, self.params, values):
            if b.kind == "real":
                x[ps] = float(np.clip(np.real(v), -1.0, 1.0))
            elif b.kind == "complex":
                x[ps] = float(np.angle(v))
            else:
                U, _sv, Vh = np.linalg.svd(np.asarray(v, dtype=complex))
                u, vv = U[:, 0], Vh[0].conj()
                x[ps] = np.concatenate([u.real, u.imag, vv.real, vv.imag])
        return x

    def unpack(self, x: np.ndarray) -> list[Any]:
        """Block values (``t``, ``e^{j theta}``, or ``(u_hat, v_hat, |u|, |v|)``)."""
        out: list[Any] = []
        for b, ps in zip(self.blocks, self.params):
            xi = x[ps]
            if b.kind == "real":
                out.append(float(xi[0]))
            elif b.kind == "complex":
                out.append(complex(np.exp(1j * xi[0])))
            else:
                p, q = b.rows, b.cols
                u = xi[:p] + 1j * xi[p : 2 * p]
                v = xi[2 * p : 2 * p + q] + 1j * xi[2 * p + q :]
                nu, nv = max(np.linalg.norm(u), _TINY), max(np.linalg.norm(v), _TINY)
                out.append((u / nu, v / nv, nu, nv))
        return out

    def q_of(self, x: np.ndarray, vals: list[Any] | None = None) -> np.ndarray:
        vals = self.unpack(x) if vals is None else vals
        return self.assemble([v if not isinstance(v, tuple) else np.outer(v[0], v[1].conj())
                              for v in vals])

    def gradient(self, vals: list[Any], h: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Complex gradient ``d lambda / dx`` (``d lambda = h^H dQ r``) at ``unpack(x)``."""
        g = np.zeros(self.nparams, dtype=complex)
        for b, ps, rs, cs, v in zip(self.blocks, self.params, self.rows, self.cols, vals):
            hi, ri = h[rs], r[cs]
            if b.kind == "real":
                g[ps] = np.vdot(hi, ri)
            elif b.kind == "complex":
                g[ps] = 1j * v * np.vdot(hi, ri)
            else:
                uh, vh, nu, nv = v
                alpha = np.vdot(vh, ri)  # v^H r
                beta = np.vdot(hi, uh)  # h^H u
                hu = hi.conj()
                # d u_hat = (du - u_hat Re(u_hat^H du)) / |u|
                g_ur = alpha * (hu - beta * uh.real) / nu
                g_ui = alpha * (1j * hu - beta * uh.imag) / nu
                # d v_hat^H r = (dv^H r - (v_hat^H r) Re(v_hat^H dv)) / |v|
                g_vr = beta * (ri - alpha * vh.real) / nv
                g_vi = beta * (-1j * ri - alpha * vh.imag) / nv
                g[ps] = np.concatenate([g_ur, g_ui, g_vr, g_vi])
        return g

    def random_params(self, rng: np.random.Generator) -> np.ndarray:
        """Parameters of a random extreme point (real scalars uniform on ``[-1, 1]``)."""
        x = rng.standard_normal(self.nparams)
        for b, ps in zip(self.blocks, self.params):
            if b.kind == "real":
                x[ps] = rng.uniform(-1.0, 1.0)
            elif b.kind == "complex":
                x[ps] = rng.uniform(-np.pi, np.pi)
        return x


def _usable(A: np.ndarray) -> list[complex]:
    """Eigenvalues not close to the imaginary axis, by decreasing modulus."""
    lam = np.linalg.eigvals(A)
    ok = [complex(lv) for lv in lam if abs(lv.real) >= 1e-2 * abs(lv) and abs(lv) > 1e-12]
    return sorted(ok, key=lambda v: -abs(v))


def _leading(A: np.ndarray) -> complex | None:
    """The eigenvalue of largest modulus among those not close to the imaginary axis."""
    ok = _usable(A)
    return ok[0] if ok else None


def _residual(M: np.ndarray, delta: np.ndarray, norm_m: float) -> tuple[float, float]:
    """``(sigma_min(I - M delta) / (1 + ||M|| ||delta||), sigma_min(I - M delta))``."""
    A = np.eye(M.shape[0]) - M @ delta
    smin = float(np.linalg.svd(A, compute_uv=False)[-1])
    return smin / (1.0 + norm_m * float(np.linalg.norm(delta, 2))), smin


def _balance_factors(M: np.ndarray, s: BlockStructure, sweeps: int = 40) -> np.ndarray:
    """Powers of two ``l`` (one per block) for which ``L M L^-1`` is Osborne-balanced.

    ``L`` is ``l_i`` times the identity on block ``i`` (on the output space of ``M``, the
    columns of ``Delta``) and the same on the input space: it commutes with every
    ``Delta`` of the structure, so ``det(I - L M L^-1 Delta) = det(I - M Delta)`` and
    ``mu`` is unchanged. Block-scalar Osborne sweeps minimise the Frobenius norm of the
    off-diagonal blocks; powers of two make the similarity exact in floating point.
    """
    lam = np.log2(osborne_balance(M, s, sweeps))
    lam -= lam.mean()
    return np.exp2(np.clip(np.round(lam), -400, 400))


def _apply_balance(M: np.ndarray, s: BlockStructure, lam: np.ndarray) -> np.ndarray:
    """``L M L^-1`` (exact: ``lam`` are powers of two)."""
    left = np.repeat(lam, [b.cols for b in s])
    right = np.repeat(lam, [b.rows for b in s])
    return (left[:, None] * M) / right[None, :]


def _norm_up(Q: np.ndarray, s: BlockStructure) -> float:
    """An upper bound of ``sigma_max(Q)`` for ``Q`` in the structure (block by block)."""
    out = 0.0
    for b, rs, cs in zip(s.blocks, s.row_slices(), s.col_slices()):
        blk = Q[rs, cs]
        if b.is_scalar:  # |q| is faithful (one ulp)
            v = float(np.abs(blk[0, 0])) * (1.0 + 4 * _U)
        else:  # Frobenius >= spectral norm; the sum of squares and sqrt round at most size + 4 times
            v = float(np.sqrt(np.sum(np.abs(blk) ** 2))) * (1.0 + (4 * blk.size + 16) * _U)
        out = max(out, math.nextafter(v, math.inf))
    return out


class _Search:
    """State of one lower-bound search on the balanced ``Mb = L M L^-1`` (``Mn = Mb / ||Mb||``)."""

    def __init__(self, M: np.ndarray, structure: BlockStructure, tol: float) -> None:
        self.M = M
        self.Mb = _apply_balance(M, structure, _balance_factors(M, structure))
        self.norm_m = min(float(np.linalg.norm(self.Mb, 2)), float(np.linalg.norm(M, 2)))
        self.Mn = self.Mb / self.norm_m
        self.lay = _Layout(structure)
        self.m_is_real = not np.any(M.imag)
        self.structure = structure
        self.tol = tol
        # best candidates: (value, delta) with a proof "enclosed" / "floating-point"
        self.found: dict[str, tuple[float, np.ndarray]] = {}
        self.iterations = 0

    @property
    def best_value(self) -> float:
        return max((v for v, _ in self.found.values()), default=0.0)

    def result(self) -> tuple[float, np.ndarray, str] | None:
        """The reported candidate: the enclosed one unless a floating-point one is clearly larger."""
        enc, fp = self.found.get("enclosed"), self.found.get("floating-point")
        if enc is not None and (fp is None or enc[0] >= fp[0] * (1 - 1e-8)):
            return enc[0], enc[1], "enclosed"
        if fp is not None:
            return fp[0], fp[1], "floating-point"
        return None

    def _record(self, proof: str, value: float, delta: np.ndarray) -> None:
        if value > 0 and (proof not in self.found or value > self.found[proof][0]):
            self.found[proof] = (value, delta)

    # ------------------------------------------------------------ verification
    def certify(self, Q: np.ndarray) -> float:
        """Try the eigenvalues of ``Mn Q`` as certificates; return the best value found (>= 0)."""
        if not np.all(np.isfinite(Q)):
            return self.best_value
        lam, yl, xr = scipy.linalg.eig(self.Mn @ Q, left=True, right=True)
        cands: list[tuple[float, int]] = []
        for i, lv in enumerate(lam):
            if not np.isfinite(lv) or abs(lv) <= 1e-14:
                continue
            if not self.lay.has_real:
                cands.append((abs(lv), i))
            elif lv.real > 0 and abs(lv.imag) <= 1e-8 * abs(lv):
                cands.append((lv.real, i))
        cands.sort(key=lambda c: -c[0])
        n_q = max(float(np.linalg.norm(Q, 2)), _TINY)
        for lam_r, i in cands:
            if lam_r * self.norm_m / n_q <= self.best_value * (1 - 1e-12):
                break
            self.try_eigenvalue(Q, lam, i, xr[:, i], yl[:, i])
        return self.best_value

    def try_eigenvalue(self, Q: np.ndarray, lam: np.ndarray, i: int, x: np.ndarray, y: np.ndarray) -> None:
        """Certify ``Delta = Q / lambda`` for the eigenvalue ``lam[i]`` of ``Mn Q``.

        First a rigorous enclosure of an eigenvalue of the exact ``Mb Q`` (``"enclosed"``);
        otherwise a floating-point check (``"floating-point"``): the eigenvalue must be
        well conditioned (or, without real blocks, replaced by the mean of its cluster,
        which is well conditioned and below the modulus of some eigenvalue of the
        cluster), and with real blocks its imaginary part must be at the rounding level,
        since only a real ``lambda`` gives a real ``Delta``.
        """
        s, lay = self.structure, self.lay
        lv = complex(lam[i])
        nq = _norm_up(Q, s)
        real_case = lay.has_real and self.m_is_real and not np.any(Q.imag)
        if not lay.has_real or real_case:
            lb = lv * self.norm_m if not real_case else lv.real * self.norm_m
            xv = x if not real_case else np.real(x * np.conj(x[np.argmax(np.abs(x))]))
            rho = eigenvalue_enclosure(self.Mb, Q, lb, xv, real=real_case)
            if math.isfinite(rho):
                low = math.nextafter(abs(lb) * (1 - 2 * _U) - rho, -math.inf)
                value = math.nextafter(low / nq, -math.inf)
                if value > 0:
                    self._record("enclosed", min(value, self.norm_m), Q / lb)
                return
        # floating-point check: LAPACK's eigenvalue is exact for Mn Q + E, ||E|| <~ 8 m u ||Mn Q||,
        # so to first order it is within kappa ||E|| of an eigenvalue of Mn Q
        m = len(lam)
        yx = abs(np.vdot(y, x))
        kappa = float(np.linalg.norm(x) * np.linalg.norm(y) / yx) if yx > 0 else math.inf
        forward = kappa * (8 * m + 8) * _U * float(np.linalg.norm(Q, 2))
        cluster = False
        if not forward <= 1e-4 * abs(lv):
            if lay.has_real:
                return
            # a (nearly) defective eigenvalue: its computed value is off by up to (u ||A||)^(1/k);
            # the mean of its cluster is well conditioned, and some eigenvalue of the cluster has
            # at least its modulus (a complex scaling of Q reaches it)
            near = np.abs(lam - lv) <= 1e-2 * abs(lv)
            if int(near.sum()) < 2:
                return
            lv = complex(np.mean(lam[near]))
            forward = 0.0
            cluster = True
        if lay.has_real:
            if abs(lv.imag) > max(forward, 64 * m * _U * abs(lv)):
                return  # a real Delta would leave I - M Delta nonsingular by more than rounding
            lv = complex(lv.real)
        delta = Q / (lv * self.norm_m)
        if not np.all(np.isfinite(delta)) or not s.is_member(delta, tol=1e-12):
            return
        vals = [v.real if b.kind == "real" else v for b, v in zip(s.blocks, s.split(delta))]
        delta = s.assemble(vals)
        smax = float(np.linalg.norm(delta, 2))
        if smax <= 0:
            return
        value = 1.0 / smax
        if value > self.norm_m:  # rounding: mu <= sigma_max(M) always
            delta = delta * (value / self.norm_m)
            value = min(1.0 / float(np.linalg.norm(delta, 2)), self.norm_m)
        if not cluster:
            res, res_abs = _residual(self.Mb, delta, float(np.linalg.norm(self.Mb, 2)))
            if res > RESIDUAL_TOL or res_abs > ABS_RESIDUAL_TOL:
                return
        value *= 1.0 - forward / abs(lv)  # the first-order forward error of the eigenvalue
        self._record("floating-point", value, delta)

    # ------------------------------------------------------------ power iteration
    def power(self, rng: np.random.Generator, max_iter: int) -> tuple[list[Any], float]:
        nq, np_ = self.Mn.shape
        Mn, MnH, lay = self.Mn, self.Mn.conj().T, self.lay
        b = rng.standard_normal(np_) + 1j * rng.standard_normal(np_)
        w = rng.standard_normal(np_) + 1j * rng.standard_normal(np_)
        b /= np.linalg.norm(b)
        w /= np.linalg.norm(w)
        beta_old = -1.0
        vals = lay.align(np.zeros(nq), w)
        beta = 0.0
        for _ in range(max_iter):
            self.iterations += 1
            a = Mn @ b
            beta = float(np.linalg.norm(a))
            if beta < _TINY:
                break
            a /= beta
            z = lay.assemble(lay.align(a, w)).conj().T @ w
            w = MnH @ z
            nw = np.linalg.norm(w)
            if nw < _TINY:
                break
            w /= nw
            vals = lay.align(a, w)
            b = lay.assemble(vals) @ a
            nb = np.linalg.norm(b)
            if nb < _TINY:
                break
            b /= nb
            if abs(beta - beta_old) <= self.tol * max(beta, 1e-300):
                break
            beta_old = beta
        return vals, beta

    # ------------------------------------------------------------ refinement
    def refine(self, x0: np.ndarray, maxiter: int) -> np.ndarray:
        """Complex blocks only: maximise ``|lambda_max(Mn Q(x))|`` from ``x0`` (SLSQP)."""
        lay, Mn = self.lay, self.Mn
        cache: dict[bytes, tuple[complex, np.ndarray]] = {}

        def evaluate(x: np.ndarray) -> tuple[complex, np.ndarray]:
            key = x.tobytes()
            if key not in cache:
                vals = lay.unpack(x)
                lam, yl, xr = scipy.linalg.eig(Mn @ lay.q_of(x, vals), left=True, right=True)
                k = int(np.argmax(np.abs(lam)))
                lv, y, r = lam[k], yl[:, k], xr[:, k]
                c = np.vdot(y, r)
                if abs(c) < 1e-14 * np.linalg.norm(y) * np.linalg.norm(r):
                    g = np.zeros(lay.nparams, dtype=complex)  # defective: no gradient
                else:
                    g = lay.gradient(vals, Mn.conj().T @ y, r) / c
                cache.clear()
                cache[key] = (complex(lv), g)
            return cache[key]

        def fun(x: np.ndarray) -> float:
            return -abs(evaluate(x)[0]) ** 2

        def jac(x: np.ndarray) -> np.ndarray:
            lv, g = evaluate(x)
            return -2.0 * np.real(np.conj(lv) * g)

        # BFGS (numpy) rather than SLSQP/L-BFGS-B: on tiny problems their compiled code
        # calls threaded BLAS, which is 50x slower on a loaded machine
        res = scipy.optimize.minimize(fun, x0, jac=jac, method="BFGS",
                                      options={"maxiter": maxiter, "gtol": 1e-12})
        self.iterations += int(res.nit)
        return np.asarray(res.x, dtype=float)

    def mixed_start(self, Q0: np.ndarray, lam0: complex) -> _MixedRun:
        """A refinement run with real blocks from ``Q0``, following ``lam0``."""
        if lam0.real < 0:
            Q0, lam0 = -Q0, -lam0
        return _MixedRun(self, Q0, lam0)


class _MixedRun:
    """With real blocks: maximise ``Re lambda(Mn Q)`` subject to ``Im lambda = 0``.

    ``Q`` runs over extreme points; real scalars are ``sin(s)`` so that the problem is
    unconstrained apart from ``Im lambda = 0``, which an augmented Lagrangian handles
    (BFGS inner solves), followed by minimum-norm Newton steps. The eigenvalue
    nearest the one of the last accepted iterate is followed.
    """

    def __init__(self, search: _Search, Q0: np.ndarray, lam0: complex) -> None:
        self.search = search
        lay = self.lay = search.lay
        self.real_idx = np.array([ps.start for b, ps in zip(lay.blocks, lay.params)
                                  if b.kind == "real"], dtype=int)
        x = lay.to_params(search.structure.split(Q0))
        x[self.real_idx] = np.arcsin(np.clip(x[self.real_idx], -1.0, 1.0))
        self.s = x
        self.ref = complex(lam0)
        self.need_imag = not (all(b.kind == "real" for b in lay.blocks) and search.m_is_real)
        self.lam: complex | None = None  # eigenvalue at s once s is feasible
        self.h = 0.1  # current step length
        self.dead = False
        self._cache: dict[tuple[bytes, complex], tuple[complex, np.ndarray]] = {}

    def q_of(self, s: np.ndarray) -> np.ndarray:
        x = s.copy()
        x[self.real_idx] = np.sin(s[self.real_idx])
        return self.lay.q_of(x)

    def evaluate(self, s: np.ndarray) -> tuple[complex, np.ndarray]:
        key = (s.tobytes(), self.ref)
        if key not in self._cache:
            lay, Mn = self.lay, self.search.Mn
            x = s.copy()
            x[self.real_idx] = np.sin(s[self.real_idx])
            vals = lay.unpack(x)
            lam, yl, xr = scipy.linalg.eig(Mn @ lay.q_of(x, vals), left=True, right=True)
            k = int(np.argmin(np.abs(lam - self.ref)))
            lv, w, r = lam[k], yl[:, k], xr[:, k]
            c = np.vdot(w, r)
            if abs(c) < 1e-14 * np.linalg.norm(w) * np.linalg.norm(r):
                g = np.zeros(s.size, dtype=complex)  # defective eigenvalue: no gradient
            else:
                g = lay.gradient(vals, Mn.conj().T @ w, r) / c
                g[self.real_idx] *= np.cos(s[self.real_idx])
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[key] = (complex(lv), g)
        return self._cache[key]

    def restore(self, s: np.ndarray, ref: complex, steps: int = 12
                ) -> tuple[np.ndarray, complex] | None:
        """Minimum-norm Newton steps on ``arg lambda = 0`` (not ``Im lambda = 0``, which
        is also met by shrinking ``Q`` to ``lambda = 0``); None if they fail."""
        self.ref = ref
        lv, g = self.evaluate(s)
        for _ in range(steps):
            th = float(np.angle(lv))
            if lv.real > 0 and abs(th) <= 1e-14:
                return s, lv
            if not self.need_imag and lv.real > 0 and abs(lv.imag) <= 1e-14 * abs(lv):
                return s, lv
            if lv.real <= 0 or not np.all(np.isfinite(g)):
                return None
            gt = np.imag(g / lv)
            n2 = float(gt @ gt)
            if n2 <= 1e-30:
                return None
            step = -th * gt / n2
            for _half in range(4):  # damped: |theta| must decrease
                trial = s + step
                self.ref = lv
                lt, gtr = self.evaluate(trial)
                if abs(np.angle(lt)) < abs(th) and lt.real > 0:
                    s, lv, g = trial, lt, gtr
                    break
                step = 0.5 * step
            else:
                return None
            self.search.iterations += 1
        return (s, lv) if abs(np.angle(lv)) <= 1e-10 and lv.real > 0 else None

    def run(self, maxiter: int) -> None:
        """Ascent of ``Re lambda`` along ``arg lambda = 0``: projected gradient steps of
        adaptive length, each followed by :meth:`restore`."""
        got = self.restore(self.s, self.ref) if self.lam is None else (self.s, self.lam)
        if got is None:
            self.dead = True
            return
        s, lv = got
        h, stall = self.h, 0
        g_prev: np.ndarray | None = None
        d_prev = np.zeros(s.size)
        for _ in range(maxiter):
            if h < 1e-9:
                break
            g = self.evaluate(s)[1]
            gr, gt = g.real, np.zeros(s.size)
            if self.need_imag:
                gt = np.imag(g / lv)
                n2 = float(gt @ gt)
                gt = gt / np.sqrt(n2) if n2 > 1e-30 else np.zeros(s.size)
                gr = gr - (gr @ gt) * gt
            if float(np.linalg.norm(gr)) <= 1e-15:
                break
            # Polak-Ribiere conjugate direction in the tangent space (reset after a failure)
            d = gr
            if g_prev is not None:
                beta = max(0.0, float(gr @ (gr - g_prev)) / float(g_prev @ g_prev))
                d = gr + beta * (d_prev - (d_prev @ gt) * gt)
                if float(d @ gr) <= 0:
                    d = gr
            got = self.restore(s + h * d / float(np.linalg.norm(d)), lv, steps=6)
            self.search.iterations += 1
            if got is not None and got[1].real > lv.real:
                gain = (got[1].real - lv.real) / lv.real
                s, lv = got
                g_prev, d_prev = gr, d
                h = min(2.0 * h, 1.0)
                stall = stall + 1 if gain < 1e-12 else 0
                if stall >= 3:
                    break
            else:
                h /= 4.0
                g_prev = None
        # real parameters close to +-1 converge slowly in s (sin is flat there): snap them
        t = np.sin(s[self.real_idx])
        near = np.abs(t) > 1.0 - 1e-3
        if np.any(near) and np.any(np.abs(t[near]) < 1.0):
            snapped = s.copy()
            snapped[self.real_idx[near]] = np.sign(t[near]) * (np.pi / 2)
            got = self.restore(snapped, lv)
            if got is not None and got[1].real > lv.real:
                s, lv = got
        self.s, self.lam, self.h, self.ref = s, lv, h, lv

    @property
    def value(self) -> float:
        return -np.inf if self.dead or self.lam is None else self.lam.real

    def certify(self) -> None:
        self.search.certify(self.q_of(self.s))


# --------------------------------------------------------------------------- public API
@with_single_blas_thread
def mu_lower_bound(
    M: Any,
    structure: BlockStructure | str | Any,
    *,
    restarts: int = 8,
    seed: int | None = 0,
    max_iter: int = 100,
    tol: float = 1e-10,
) -> MuLowerBound:
    """Verified lower bound of the mixed structured singular value ``mu(M)``.

    A lower bound of mu; 0 means that no destabilising structured perturbation was
    found. Power iteration from ``restarts`` random starts (Packard-Fan-Doyle,
    Young-Doyle) is followed by a local maximisation of the largest real positive
    eigenvalue of ``M Q`` over extreme points ``Q`` of the unit structured ball, and
    every candidate is re-verified before it is reported (see the module docstring).

    Parameters
    ----------
    M : array_like
        Complex matrix of shape ``structure.matrix_shape`` (``Q x P``).
    structure : BlockStructure, str or array_like
        Block structure of ``Delta`` (``P x Q``): a :class:`BlockStructure`, a string
        such as ``"r1 r1 f2 c1 c1"`` or a mussv BLK array.
    restarts : int, optional
        Number of random starts of the power iteration (>= 1).
    seed : int or None, optional
        Seed of the :class:`numpy.random.Generator` for the starts.
    max_iter : int, optional
        Maximum power iterations per start; the refinement runs at most
        ``max(50, max_iter // 2)`` steps per run.
    tol : float, optional
        Relative change of the power-iteration estimate that ends a start.

    Returns
    -------
    MuLowerBound
        ``value <= 1 / sigma_max(delta)`` with ``delta`` in the structure, ``I - M delta``
        singular to working precision, ``value <= sigma_max(M)`` and ``proof`` saying how
        it is backed (``"enclosed"``: proved); or ``value = 0.0``, ``delta = None``,
        ``proof = "none"``.

    Raises
    ------
    StructureError
        If the structure is malformed, ``M`` does not fit it or contains NaN/inf, or
        an option is out of range.

    See Also
    --------
    robustgain.uncertainty.BlockStructure

    References
    ----------
    P. M. Young, J. C. Doyle, "Computation of mu with real and complex uncertainties",
    Proc. 29th IEEE CDC, 1990. A. Packard, M. K. H. Fan, J. C. Doyle, "A power method
    for the structured singular value", Proc. 27th IEEE CDC, 1988.

    Examples
    --------
    One full complex block gives ``sigma_max(M)``; one repeated complex scalar gives
    the spectral radius:

    >>> import numpy as np
    >>> M = np.array([[1.0, 2.0], [0.0, 3.0]])
    >>> round(mu_lower_bound(M, "f2").value, 6), round(float(np.linalg.norm(M, 2)), 6)
    (3.650282, 3.650282)
    >>> lb = mu_lower_bound(M, "c2")
    >>> round(lb.value, 9), lb.proof
    (3.0, 'enclosed')
    >>> bool(np.isclose(np.linalg.det(np.eye(2) - M @ lb.delta), 0, atol=1e-9))
    True
    >>> mu_lower_bound(np.array([[0.0, -1.0], [1.0, 0.0]]), "r2").value  # no real eigenvalue
    0.0
    """
    t0 = time.perf_counter()
    s = BlockStructure.coerce(structure)
    A = s.check_matrix(M)
    if isinstance(restarts, bool) or not isinstance(restarts, int | np.integer) or restarts < 1:
        raise StructureError(f"restarts: expected an integer >= 1, got {restarts!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 1:
        raise StructureError(f"max_iter: expected an integer >= 1, got {max_iter!r}")
    if not (isinstance(tol, int | float) and np.isfinite(tol) and tol > 0):
        raise StructureError(f"tol: expected a finite number > 0, got {tol!r}")
    restarts, max_iter = int(restarts), int(max_iter)

    if not np.any(A):
        return MuLowerBound(0.0, None, 0.0, 0, 0, time.perf_counter() - t0)
    search = _Search(A, s, float(tol))
    lay = search.lay
    rng = np.random.default_rng(seed)

    # 1. power iteration from random starts; every candidate is certified as it is
    cands: list[tuple[float, list[Any]]] = []
    for _ in range(restarts):
        vals, beta = search.power(rng, max_iter)
        cands.append((beta, vals))
        search.certify(lay.assemble(vals))
    cands.sort(key=lambda c: -c[0])
    refine_iter = max(50, max_iter // 2)

    # 2. local refinement
    if not lay.has_real:
        for _beta, vals in cands[: max(2, restarts // 2)]:
            x = search.refine(lay.to_params(vals), maxiter=refine_iter)
            search.certify(lay.q_of(x))
    else:
        # with real blocks the eigenvalue followed matters: refine the leading eigenvalue of
        # the best distinct power-iteration points, and of random extreme points
        starts: list[tuple[np.ndarray, complex]] = []
        for _beta, vals in cands:
            Q0 = lay.assemble(vals)
            lv = _leading(search.Mn @ Q0)
            if lv is not None and all(abs(lv - l2) > 1e-6 * abs(lv) for _, l2 in starts):
                starts.append((Q0, lv))
        starts = starts[: (restarts + 1) // 2]
        n_random = restarts - len(starts) + (restarts // 2 if s.size <= _SMALL else 0)
        for i in range(n_random):
            # at the optimum the critical eigenvalue need not be the leading one
            Q0 = lay.q_of(lay.random_params(rng))
            lams = _usable(search.Mn @ Q0)
            if lams:
                starts.append((Q0, lams[i % min(len(lams), 4)]))
        # short runs from every start, then the best few to convergence
        runs = [search.mixed_start(Q0, lv) for Q0, lv in starts]
        for run in runs:
            run.run(_SCREEN_ITER)
            run.certify()
        runs.sort(key=lambda r: -r.value)
        for run in runs[:_FULL_RUNS]:
            run.run(refine_iter)
            run.certify()

    elapsed = time.perf_counter() - t0
    got = search.result()
    if got is None:
        return MuLowerBound(0.0, None, 0.0, search.iterations, restarts, elapsed)
    value, delta, proof = got
    res, _ = _residual(A, delta, float(np.linalg.norm(A, 2)))
    return MuLowerBound(float(value), delta, float(res), search.iterations, restarts, elapsed, proof)
