"""Certified upper bound of the structured singular value (mixed real/complex mu).

Fan--Tits--Doyle D,G scalings in LMI form (Fan, Tits and Doyle, "Robustness in the presence of
mixed parametric uncertainty and unmodeled dynamics", IEEE Trans. Automatic Control 36(1), 1991):
``mu(M) <= beta`` if there are ``D > 0`` commuting with ``Delta`` and Hermitian ``G``
(nonzero only on real blocks) with

    M^H D_L M + j (G M - M^H G) - beta^2 D_R  <  0.

For fixed scalings the smallest such ``beta^2`` is a generalized eigenvalue. The scalings
are improved by a Dinkelbach-type iteration of convex LMI steps, each solved in the
coordinates of the previous scaling (so that badly scaled matrices stay well conditioned)
within a trust region (every D block ``>= DFLOOR I`` there, G at most ``GFACTOR`` times its
current size). The steps are solved by the built-in dense barrier method (numpy); CVXPY +
Clarabel solves the same step on request (``solver=``), as a fallback when the barrier
method makes no progress, and as a polish without trust region when the iteration stalls
on a structure with real blocks.

The value reported is proved once per bound, rounding errors included
(:func:`certify_scalings`, :mod:`robustgain.mu.verified`); a solver status is never taken
on trust.
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robustgain.errors import InputError
from robustgain.files import complex_to_json
from robustgain.mu._balance import osborne_balance
from robustgain.mu._hessian import HessianLayout
from robustgain.mu._newton import damped_newton_step
from robustgain.mu.verified import prove_upper_bound
from robustgain.threads import with_single_blas_thread
from robustgain.uncertainty import BlockStructure

__all__ = ["SOLVERS", "MuUpperBound", "Scalings", "certify_scalings", "mu_upper_bound"]

#: relative margin added to the generalized eigenvalue so that the LMI is strictly negative
_MARGIN = 1e-13
#: trust region of one LMI step (both solver paths solve the same problem): every D block
#: ``>= DFLOOR I`` in the current coordinates (``trace(D_R) = P`` there), every G block of
#: spectral norm ``<= max(GFLOOR, GFACTOR * current)``
DFLOOR, GFLOOR, GFACTOR = 0.5, 10.0, 10.0
#: from this size of Delta on, the barrier derivatives are formed from small matrices (O(P^3) per
#: evaluation) instead of one coefficient matrix per parameter (O(m P^3 + m^2 P^2))
STRUCTURED_MIN_SIZE = 24


# ----------------------------------------------------------------------------- scalings
@dataclass(frozen=True)
class Scalings:
    """D and G scalings, block by block, for one block structure.

    ``d[i]`` is a Hermitian positive definite ``r x r`` matrix for a repeated scalar
    block of size ``r`` and a ``1 x 1`` positive number for a full block; ``g[i]`` is
    Hermitian ``r x r`` for real blocks and ``None`` otherwise.
    """

    structure: BlockStructure
    d: tuple[np.ndarray, ...]
    g: tuple[np.ndarray | None, ...]

    @classmethod
    def identity(cls, structure: BlockStructure) -> Scalings:
        d = tuple(np.eye(b.rows if b.is_scalar else 1, dtype=complex) for b in structure)
        g = tuple(np.zeros((b.rows, b.rows), complex) if b.kind == "real" else None for b in structure)
        return cls(structure, d, g)

    def D_left(self) -> np.ndarray:
        """``D`` on the output space of ``M`` (``Q x Q``)."""
        return self._diag(lambda b, d: d if b.is_scalar else d[0, 0] * np.eye(b.cols), cols=True)

    def D_right(self) -> np.ndarray:
        """``D`` on the input space of ``M`` (``P x P``)."""
        return self._diag(lambda b, d: d if b.is_scalar else d[0, 0] * np.eye(b.rows), cols=False)

    def G_matrix(self) -> np.ndarray:
        """``G`` as a ``P x Q`` matrix (nonzero on real blocks only)."""
        P, Q = self.structure.delta_shape
        G = np.zeros((P, Q), complex)
        for rs, cs, g in zip(self.structure.row_slices(), self.structure.col_slices(), self.g):
            if g is not None:
                G[rs, cs] = g
        return G

    def _diag(self, pick, cols: bool) -> np.ndarray:
        n = self.structure.delta_shape[1 if cols else 0]
        out = np.zeros((n, n), complex)
        slices = self.structure.col_slices() if cols else self.structure.row_slices()
        for b, s, d in zip(self.structure, slices, self.d):
            out[s, s] = pick(b, d)
        return out

    def min_d_eigenvalue(self) -> float:
        return min(float(np.linalg.eigvalsh(0.5 * (d + d.conj().T)).min()) for d in self.d)

    def half_powers(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Block square roots ``D^(1/2)`` and ``D^(-1/2)`` (per block of ``d``)."""
        roots, inv_roots = [], []
        for d in self.d:
            if d.shape == (1, 1):  # scalar and full blocks: no eigendecomposition needed
                w1 = float(d[0, 0].real)
                if not w1 > 0:
                    raise np.linalg.LinAlgError("D not positive definite")
                r1 = math.sqrt(w1)
                roots.append(np.array([[r1]], dtype=complex))
                inv_roots.append(np.array([[1.0 / r1]], dtype=complex))
                continue
            w, V = np.linalg.eigh(0.5 * (d + d.conj().T))
            if w.min() <= 0:
                raise np.linalg.LinAlgError("D not positive definite")
            roots.append((V * np.sqrt(w)) @ V.conj().T)
            inv_roots.append((V / np.sqrt(w)) @ V.conj().T)
        return roots, inv_roots

    def normalised(self, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(Mt, Gt)`` with ``Mt = D_L^(1/2) M D_R^(-1/2)``, ``Gt = D_R^(-1/2) G D_L^(-1/2)``."""
        s = self.structure
        if all(d.shape == (1, 1) for d in self.d):  # diagonal D (scalar and full blocks): scale by vectors
            dv = np.array([float(d[0, 0].real) for d in self.d])
            if not np.all(dv > 0):
                raise np.linalg.LinAlgError("D not positive definite")
            left = np.repeat(np.sqrt(dv), [b.cols for b in s])
            right = np.repeat(1.0 / np.sqrt(dv), [b.rows for b in s])
            Mt = (left[:, None] * np.asarray(M, dtype=complex)) * right[None, :]
            P, Q = s.delta_shape
            Gt = np.zeros((P, Q), complex)
            for rs, cs, g, dk in zip(s.row_slices(), s.col_slices(), self.g, dv):
                if g is not None:
                    Gt[rs, cs] = g / dk
            return Mt, Gt
        roots, inv_roots = self.half_powers()
        Mt = np.array(M, dtype=complex)
        # scale rows of M (output space, col slices of Delta) and columns (row slices)
        for b, cs, r in zip(s, s.col_slices(), roots):
            left = r if b.is_scalar else r[0, 0] * np.eye(b.cols)
            Mt[cs, :] = left @ Mt[cs, :]
        for b, rs, ir in zip(s, s.row_slices(), inv_roots):
            right = ir if b.is_scalar else ir[0, 0] * np.eye(b.rows)
            Mt[:, rs] = Mt[:, rs] @ right
        P, Q = s.delta_shape
        Gt = np.zeros((P, Q), complex)
        for rs, cs, g, ir in zip(s.row_slices(), s.col_slices(), self.g, inv_roots):
            if g is not None:
                Gt[rs, cs] = ir @ g @ ir
        return Mt, Gt

    def to_dict(self) -> dict[str, Any]:
        return {"D": complex_to_json(self.D_right()), "D_left": complex_to_json(self.D_left()),
                "G": complex_to_json(self.G_matrix())}


def _normalised_lmi(Mt: np.ndarray, Gt: np.ndarray) -> np.ndarray:
    """``Mt^H Mt + j (Gt Mt - Mt^H Gt)``: its largest eigenvalue is the certified ``beta^2``."""
    GM = Gt @ Mt  # G is P x Q: j(G M - M^H G^H) is P x P also for non-square full blocks
    X = Mt.conj().T @ Mt + 1j * (GM - GM.conj().T)
    return 0.5 * (X + X.conj().T)


def _estimate(M: np.ndarray, scalings: Scalings) -> tuple[float, float]:
    """Fast floating-point value of the bound that ``scalings`` give (used inside the iteration).

    ``(value, certificate)``: ``certificate`` is the largest eigenvalue of the normalised LMI
    at ``value`` (negative), computed in floating point; ``(inf, nan)`` when ``D`` is not
    positive definite. Only :func:`certify_scalings` turns a value into a proof.
    """
    try:
        Mt, Gt = scalings.normalised(M)
    except np.linalg.LinAlgError:
        return float("inf"), float("nan")
    X = _normalised_lmi(Mt, Gt)
    lam = np.linalg.eigvalsh(X)
    lam_max = max(float(lam[-1]), 0.0)
    tiny = np.finfo(float).tiny
    value2 = lam_max * (1.0 + _MARGIN) + _MARGIN * float(np.abs(lam).max(initial=0.0)) + tiny
    cert = float(np.linalg.eigvalsh(X - value2 * np.eye(Mt.shape[1]))[-1])
    if not cert < 0:  # pragma: no cover - only if eigvalsh is wildly inaccurate
        return float("inf"), cert
    return float(np.sqrt(value2)), cert


def certify_scalings(M: np.ndarray, scalings: Scalings) -> tuple[float, float]:
    """The bound that ``scalings`` prove, rounding errors included, and its certificate.

    A floating-point estimate of the smallest ``beta^2`` is handed to
    :func:`robustgain.mu.verified.prove_upper_bound`, which proves
    ``beta^2 D_R - M^H D_L M - j(G M - M^H G^H) > 0`` and ``D > 0`` for the exact numbers the
    floats denote (a priori error bounds and a shifted Cholesky test), raising ``beta^2``
    until the proof holds. Returns ``(value, certificate)``: ``value`` is proved (``sqrt``
    rounded up); ``certificate = -margin`` with ``margin > 0`` a proven lower bound of the
    smallest eigenvalue of ``D_R^(-1/2) (value^2 D_R - ...) D_R^(-1/2)``: negative means
    proved. ``(inf, nan)`` when nothing can be proved (``D`` not provably positive definite).

    Examples
    --------
    >>> import numpy as np
    >>> from robustgain.uncertainty import BlockStructure
    >>> M = np.array([[1.0, 2.0], [0.5, 1.0]])
    >>> value, cert = certify_scalings(M, Scalings.identity(BlockStructure.parse("f2")))
    >>> round(value, 9), bool(cert < 0)       # sigma_max(M) = 2.5, proved
    (2.5, True)
    """
    est, _ = _estimate(M, scalings)
    if not math.isfinite(est):
        return float("inf"), float("nan")
    beta2, margin = prove_upper_bound(M, scalings.D_left(), scalings.D_right(), scalings.G_matrix(), est * est)
    if not math.isfinite(beta2):
        return float("inf"), float("nan")
    return math.nextafter(math.sqrt(beta2), math.inf), -float(margin)


# ----------------------------------------------------------------------------- result
@dataclass(frozen=True)
class MuUpperBound:
    """A verified upper bound of mu.

    Attributes
    ----------
    value : float
        The bound, proved by ``scalings`` with every rounding error accounted for
        (:func:`certify_scalings`, ``certificate < 0``).
    scalings : Scalings
        The D, G scalings that prove it.
    certificate : float
        Minus the proven margin: a rigorous upper bound of the largest eigenvalue of the
        normalised LMI at ``value`` (negative: proved). For ``|M|`` beyond ``2^300`` or below
        ``2^-300`` it is that of ``M / 2^k`` (exactly scaled).
    status : str
        ``"verified"`` (LMI scalings), ``"trivial"`` (no scaling verified; ``value`` is
        ``sigma_max(M)``), ``"exact"`` (structure where the D bound is exact and closed form).
    solves : int
        Convex solves used.
    solve_time : float
        Time spent inside the solver, s.
    wall_time : float
        Total time of the call, s.
    history : tuple of float
        Floating-point value of the bound after each solve; the last entry is the proved ``value``.
    """

    value: float
    scalings: Scalings
    certificate: float
    status: str
    solves: int
    solve_time: float
    wall_time: float
    history: tuple[float, ...] = field(default=())

    @property
    def D(self) -> np.ndarray:
        """``D`` (input space of ``M``, ``P x P``); see ``scalings.D_left()`` for the other side."""
        return self.scalings.D_right()

    @property
    def G(self) -> np.ndarray:
        return self.scalings.G_matrix()

    @property
    def verified(self) -> bool:
        return bool(self.certificate < 0)

    def to_dict(self) -> dict[str, Any]:
        return {"value": self.value, "certificate": self.certificate, "status": self.status,
                "solves": self.solves, "solve_time": self.solve_time, "wall_time": self.wall_time,
                "structure": str(self.scalings.structure), "history": list(self.history),
                **self.scalings.to_dict()}


# ----------------------------------------------------------------------------- balancing
def _balanced_scalings(M: np.ndarray, s: BlockStructure) -> Scalings:
    lam = osborne_balance(M, s)
    d = tuple((lam[i] ** 2) * np.eye(b.rows if b.is_scalar else 1, dtype=complex)
              for i, b in enumerate(s))
    return Scalings(s, d, Scalings.identity(s).g)


# ----------------------------------------------------------------------------- the LMI
class _ScalingLMI:
    """One compiled CVXPY problem per block structure: re-solved with new data (DPP).

    In the coordinates of the current scaling (``Mt``; current ``D = I``), minimise
    ``s`` subject to ``Mt^H D Mt + j(G Mt - Mt^H G) - t D <= s I``, written as the
    Schur complement ``[[t D - j(G Mt - Mt^H G) + s I, Mt^H D], [D Mt, D]] >= 0``, with
    ``trace(D) = trace(I)`` (the current point is feasible with ``s <= 0``) and bounds
    on ``D`` and ``G`` that keep the set compact.
    """

    def __init__(self, s: BlockStructure, dfloor: float = DFLOOR, gbound: float | None = None) -> None:
        import cvxpy as cp

        self.structure = s
        self.gbound = gbound  # a fixed bound on G (None: the trust region of the native solver)
        P, Q = s.delta_shape
        self.Mt = cp.Parameter((Q, P), complex=True)
        self.t = cp.Parameter(nonneg=True)
        self.gmax = cp.Parameter(nonneg=True)
        self.dvars, self.gvars = [], []
        cons = []
        dL_blocks, dR_blocks = [], []
        for b in s:
            if b.is_scalar:
                d = cp.Variable((b.rows, b.rows), hermitian=True) if b.rows > 1 else cp.Variable((1, 1))
                dL_blocks.append(d)
                dR_blocks.append(d)
                cons.append(d >> dfloor * np.eye(b.rows))
            else:
                d = cp.Variable((1, 1))
                dL_blocks.append(d * np.eye(b.cols) if b.cols > 1 else d)
                dR_blocks.append(d * np.eye(b.rows) if b.rows > 1 else d)
                cons += [d >= dfloor]
            self.dvars.append(d)
            if b.kind == "real":
                g = cp.Variable((b.rows, b.rows), hermitian=True) if b.rows > 1 else cp.Variable((1, 1))
                cons += [g << self.gmax * np.eye(b.rows), g >> -self.gmax * np.eye(b.rows)]
                self.gvars.append(g)
            else:
                self.gvars.append(None)
        DL = self._blkdiag(dL_blocks, [b.cols for b in s])
        DR = self._blkdiag(dR_blocks, [b.rows for b in s])
        G = self._blkdiag_rect(s)
        self.sv = cp.Variable()
        Mt = self.Mt
        herm = 1j * (G @ Mt - (G @ Mt).H)
        top = self.t * DR - herm + self.sv * np.eye(P)
        lmi = cp.bmat([[top, Mt.H @ DL], [DL @ Mt, DL]])
        cons.append(lmi >> 0)
        cons.append(cp.real(cp.trace(DR)) == float(P))
        self.problem = cp.Problem(cp.Minimize(self.sv), cons)
        self._G = G

    def _blkdiag(self, blocks, sizes):
        import cvxpy as cp

        rows = []
        for i, bi in enumerate(blocks):
            row = []
            for j in range(len(blocks)):
                row.append(bi if i == j else np.zeros((sizes[i], sizes[j])))
            rows.append(row)
        return cp.bmat(rows) if len(blocks) > 1 else blocks[0]

    def _blkdiag_rect(self, s: BlockStructure):
        import cvxpy as cp

        rows = []
        for i, bi in enumerate(s):
            row = []
            for j, bj in enumerate(s):
                if i == j and self.gvars[i] is not None:
                    row.append(self.gvars[i])
                else:
                    row.append(np.zeros((bi.rows, bj.cols)))
            rows.append(row)
        return cp.bmat(rows) if len(rows) > 1 else rows[0][0]

    def solve(self, Mt: np.ndarray, t: float, g_now: float = 0.0, G0: np.ndarray | None = None,
              solver: str = "CLARABEL") -> tuple[Scalings | None, float, float]:
        """Solve at ``t``; returns ``(scalings in current coordinates or None, s, solver time)``.

        ``g_now`` is the size of the current G (in current coordinates): the bound on G
        always leaves room around it, so the current point stays feasible. ``G0`` is
        not used (the native solver starts from it); ``solver`` names a CVXPY solver.
        """
        import cvxpy as cp

        self.Mt.value = Mt
        self.t.value = t
        self.gmax.value = max(GFLOOR, GFACTOR * g_now) if self.gbound is None else self.gbound
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                self.problem.solve(solver=solver, warm_start=True)
            except (cp.error.SolverError, ValueError):
                return None, float("nan"), time.perf_counter() - t0
        stats = self.problem.solver_stats
        st = stats.solve_time if stats is not None and stats.solve_time is not None else (
            time.perf_counter() - t0)
        if self.sv.value is None or any(d.value is None for d in self.dvars):
            return None, float("nan"), st
        d = tuple(np.atleast_2d(np.asarray(v.value, dtype=complex)) for v in self.dvars)
        g = tuple(None if v is None else np.atleast_2d(np.asarray(v.value, dtype=complex))
                  for v in self.gvars)
        d = tuple(0.5 * (x + x.conj().T) for x in d)
        g = tuple(None if x is None else 0.5 * (x + x.conj().T) for x in g)
        return Scalings(self.structure, d, g), float(self.sv.value), st


# ----------------------------------------------------------------------------- native solver
_BASES: dict[int, np.ndarray] = {}


def _herm_basis(r: int) -> np.ndarray:
    """Real basis of the Hermitian ``r x r`` matrices, shape ``(r*r, r, r)`` (diagonal first)."""
    if r not in _BASES:
        out = []
        for k in range(r):
            e = np.zeros((r, r), complex)
            e[k, k] = 1.0
            out.append(e)
        for k in range(r):
            for m in range(k + 1, r):
                e = np.zeros((r, r), complex)
                e[k, m] = e[m, k] = 1.0
                out.append(e)
                e = np.zeros((r, r), complex)
                e[k, m], e[m, k] = 1j, -1j
                out.append(e)
        _BASES[r] = np.array(out)
    return _BASES[r]


def _herm_coords(h: np.ndarray) -> list[float]:
    """Coordinates of a Hermitian matrix in :func:`_herm_basis`."""
    r = h.shape[0]
    out = [float(h[k, k].real) for k in range(r)]
    for k in range(r):
        for m in range(k + 1, r):
            out += [float(h[k, m].real), float(h[k, m].imag)]
    return out


class _NativeLMI:
    """The LMI step of :class:`_ScalingLMI` solved by a dense barrier method in numpy.

    Variables are the real coordinates ``z`` of the D and G blocks and ``s``; the
    constraints are one dense ``P x P`` LMI
    ``F(z) = s I + t D_R - Mt^H D_L Mt - j(G Mt - Mt^H G^H) >= 0``, the block bounds
    ``D_b >= DFLOOR I``, ``-gmax I <= G_b <= gmax I`` and ``trace(D_R) = P``. The Newton
    system has one row per scaling parameter, so a step costs ``O(m P^3 + m^2 P^2)``
    for ``m`` parameters (a conic solver in primal form factors a dense block of the
    size of the PSD cone instead). Damped Newton steps on the self-concordant barrier,
    long-step update of its weight, started at the current point (``D = I``,
    ``G = G0``). The result is only a candidate: the caller re-verifies it in numpy,
    as it does for any solver.
    """

    name = "native"

    def __init__(self, s: BlockStructure, gap: float = 1e-10) -> None:
        self.structure = s
        P, Q = s.delta_shape
        self.P, self.Q, self.gap = P, Q, gap
        #: centering tolerance (Newton decrement), barrier weight factor, relative stop
        self.centering, self.mu, self.relative = 1.0, 1000.0, 1e-2
        #: lower bound on every D block in the current coordinates (where the current D is I): a trust
        #: region. Measured on 42 random structures with real blocks against a plain D,G LMI bisection:
        #: with 1e-2 the composed steps drive cond(D) to ~1e8 within 3-5 solves and the iteration stalls
        #: up to 12 % above the optimum; with 0.5 none ends above it
        self.dfloor = DFLOOR
        #: bound on G (normalised coordinates): max(gfloor, gfactor * current G), spectral norm per block
        self.gfloor, self.gfactor = GFLOOR, GFACTOR
        d_rows, d_cols, g_rows, a_eq = [], [], [], []
        self.d_index: list[np.ndarray] = []
        self.g_index: list[np.ndarray | None] = []
        fam: dict[tuple[str, int], list[np.ndarray]] = {}
        n = 0
        for b, rs, cs in zip(s, s.row_slices(), s.col_slices()):
            r = b.rows if b.is_scalar else 1
            E = _herm_basis(r)
            idx = np.arange(n, n + len(E))
            n += len(E)
            self.d_index.append(idx)
            for e in E:
                dr, dl = np.zeros((P, P), complex), np.zeros((Q, Q), complex)
                dr[rs, rs] = e if b.is_scalar else np.eye(b.rows)
                dl[cs, cs] = e if b.is_scalar else np.eye(b.cols)
                d_rows.append(dr)
                d_cols.append(dl)
                a_eq.append(float(np.trace(dr).real))
            fam.setdefault(("d", r), []).append(idx)
        self.nd = n
        for b, rs, cs in zip(s, s.row_slices(), s.col_slices()):
            if b.kind != "real":
                self.g_index.append(None)
                continue
            E = _herm_basis(b.rows)
            idx = np.arange(n, n + len(E))
            n += len(E)
            self.g_index.append(idx)
            for e in E:
                gm = np.zeros((P, Q), complex)
                gm[rs, cs] = e
                g_rows.append(gm)
            fam.setdefault(("g", b.rows), []).append(idx)
        self.m = n + 1  # scaling parameters, then s
        self.DR, self.DL = np.array(d_rows), np.array(d_cols)
        self.GB = np.array(g_rows) if g_rows else np.zeros((0, P, Q), complex)
        a = np.array(a_eq + [0.0] * (self.m - self.nd))
        self.K = np.zeros((self.m + 1, self.m + 1))
        self.K[: self.m, self.m] = self.K[self.m, : self.m] = a
        # scalar bounds as linear inequalities sign * z[idx] + c > 0; matrix bounds as small LMIs
        lin_idx, lin_sign, lin_kind = [], [], []
        self.families: list[tuple[np.ndarray, np.ndarray, float, str]] = []
        for (kind, r), idxs in fam.items():
            idx = np.array(idxs)
            signs = (1.0,) if kind == "d" else (1.0, -1.0)
            for sign in signs:
                if r == 1:
                    lin_idx.append(idx[:, 0])
                    lin_sign.append(np.full(len(idx), sign))
                    lin_kind.append(np.full(len(idx), kind == "g"))
                else:
                    self.families.append((idx, _herm_basis(r), sign, kind))
        self.lin_idx = np.concatenate(lin_idx) if lin_idx else np.zeros(0, int)
        self.lin_sign = np.concatenate(lin_sign) if lin_sign else np.zeros(0)
        self.lin_g = np.concatenate(lin_kind) if lin_kind else np.zeros(0, bool)
        self.nu = P + len(self.lin_idx) + sum(i.shape[0] * E.shape[1] for i, E, _, _ in self.families)
        self.x0 = np.zeros(self.m)
        for idx in self.d_index:
            r = math.isqrt(len(idx))
            self.x0[idx[:r]] = 1.0
        self.newton_steps = 0
        self.trust_active = False
        self.layout = HessianLayout(s, self.d_index, self.g_index, _herm_basis, self.m)

    def _scalings(self, z: np.ndarray) -> Scalings:
        d, g = [], []
        for b, di, gi in zip(self.structure, self.d_index, self.g_index):
            if len(di) == 1:
                d.append(np.array([[z[di[0]]]], dtype=complex))
            else:
                d.append(np.tensordot(z[di], _herm_basis(b.rows), 1))
            g.append(None if gi is None else np.tensordot(z[gi], _herm_basis(b.rows), 1))
        return Scalings(self.structure, tuple(d), tuple(g))

    def solve(self, Mt: np.ndarray, t: float, g_now: float = 0.0,
              G0: np.ndarray | None = None) -> tuple[Scalings | None, float, float]:
        """Same contract as :meth:`_ScalingLMI.solve`; starts at ``D = I``, ``G = G0`` (the current point)."""
        from scipy.linalg.lapack import dgesv, zpotrf, zpotrs

        t0 = time.perf_counter()
        P, m = self.P, self.m
        gmax = max(self.gfloor, self.gfactor * g_now)
        # the structured path wins for blocks with one D (and G) parameter each; its Python loops over
        # repeated blocks (r^2 basis matrices) lose to the direct form (band r8 blocks: 82 s vs 15 s)
        structured = P >= STRUCTURED_MIN_SIZE and not self.layout.matrix_groups
        if structured:  # F(z) assembled from z, derivatives from small matrices (robustgain.mu._hessian)
            layout = self.layout
            MtH = Mt.conj().T

            def assemble(zv: np.ndarray) -> np.ndarray:
                sc = self._scalings(zv)
                GM = sc.G_matrix() @ Mt
                F = t * sc.D_right() - MtH @ (sc.D_left() @ Mt) - 1j * (GM - GM.conj().T)
                F = 0.5 * (F + F.conj().T)
                F[np.diag_indices(P)] += zv[-1]
                return F
        else:  # the coefficient matrices of every parameter, stacked: F(z) = z @ Fflat
            FD = t * self.DR - np.matmul(np.matmul(Mt.conj().T, self.DL), Mt)
            C = np.matmul(self.GB, Mt)
            FG = -1j * (C - np.conj(np.swapaxes(C, -1, -2)))
            Fb = np.concatenate([FD, FG, np.eye(P, dtype=complex)[None]])
            Fb = 0.5 * (Fb + np.conj(np.swapaxes(Fb, -1, -2)))
            Fflat = Fb.reshape(m, P * P)

            def assemble(zv: np.ndarray) -> np.ndarray:
                return (zv @ Fflat).reshape(P, P)
        z = self.x0.copy()
        if G0 is not None:
            for gi, rs, cs in zip(self.g_index, self.structure.row_slices(), self.structure.col_slices()):
                if gi is not None:
                    z[gi] = _herm_coords(G0[rs, cs])
        z[-1] = 0.0
        lam_min = float(np.linalg.eigvalsh(assemble(z))[0])
        z[-1] = max(0.0, -lam_min) + 0.1 * t + 1e-300
        lin_idx, lin_sign = self.lin_idx, self.lin_sign
        dfloor = self.dfloor
        lin_c = np.where(self.lin_g, gmax, -dfloor)
        fams = [(idx, E, sign, gmax if kind == "g" else -dfloor) for idx, E, sign, kind in self.families]
        diag = np.arange(0, P * P, P + 1)
        eye = np.eye(P, dtype=complex)

        def barrier(zv: np.ndarray):
            """Gradient and Hessian of ``-logdet`` of every constraint at ``zv``; None if infeasible."""
            c, info = zpotrf(assemble(zv), lower=1, clean=0)
            if info != 0:
                return None
            Finv, info = zpotrs(c, eye, lower=1)  # (zpotri is slow in threaded OpenBLAS)
            if info != 0:
                return None
            if structured:
                grad, H = layout.derivatives(0.5 * (Finv + Finv.conj().T), Mt, t)
            else:
                V = np.matmul(Finv, Fb).reshape(m, P * P)
                grad = -V[:, diag].sum(axis=1).real
                H = (V @ np.swapaxes(V.reshape(m, P, P), -1, -2).reshape(m, P * P).T).real
            if len(lin_idx):
                xs = lin_sign * zv[lin_idx] + lin_c
                if not np.all(xs > 0):
                    return None
                grad -= np.bincount(lin_idx, lin_sign / xs, m)
                H.flat[:: m + 1] += np.bincount(lin_idx, 1.0 / xs**2, m)
            for idx, E, sign, cst in fams:
                X = sign * np.einsum("bk,kij->bij", zv[idx], E) + cst * np.eye(E.shape[1])
                try:
                    np.linalg.cholesky(X)
                except np.linalg.LinAlgError:
                    return None
                Vb = sign * np.einsum("bij,kjl->bkil", np.linalg.inv(X), E)
                grad[idx] -= np.einsum("bkii->bk", Vb).real
                H[idx[:, :, None], idx[:, None, :]] += np.einsum("bkil,bnli->bkn", Vb, Vb).real
            return grad, H

        cur = barrier(z)
        if cur is None:
            return None, float("nan"), time.perf_counter() - t0
        K = self.K.copy()
        rhs = np.zeros(m + 1)
        tau = self.nu / max(t, 1e-300)
        tol = self.gap * t
        newton = 0
        while True:
            for _ in range(50):
                grad, H = cur
                grad[-1] += tau
                K[:m, :m] = H
                rhs[:m] = -grad
                _, _, sol, info = dgesv(K, rhs)
                if info != 0:
                    return None, float("nan"), time.perf_counter() - t0
                dz = sol[:m]
                newton += 1
                moved = damped_newton_step(barrier, z, dz, grad)
                if moved is None:
                    return None, float("nan"), time.perf_counter() - t0
                z, cur, dec = moved
                if dec < self.centering:
                    break
            # stop when the barrier gap is below gap * t, or small next to the improvement
            # that is available (s < 0): the outer iteration only needs a good direction then
            target = max(tol, self.relative * max(-z[-1], 0.0))
            if self.nu / tau <= target or newton > 400:
                break
            # long step, but no longer than the gap that is needed (s only decreases further)
            tau = min(tau * self.mu, max(2.0 * self.nu / target, 2.0 * tau))
        self.newton_steps = newton
        sc = self._scalings(z)
        # was the trust region active at the solution (a D block at its floor, a G block at its bound)?
        self.trust_active = (bool(len(self.lin_idx)) and bool(
            np.any(lin_sign * z[lin_idx] + lin_c < 0.05 * np.where(self.lin_g, gmax, 1.0)))) or any(
            float(np.linalg.eigvalsh(sign * np.einsum("bk,kij->bij", z[idx], E) + cst * np.eye(E.shape[1])).min())
            < 0.05 * (gmax if kind_g else 1.0)
            for (idx, E, sign, cst), kind_g in zip(fams, (k == "g" for *_, k in self.families)))
        return sc, float(z[-1]), time.perf_counter() - t0


class _PerThread(threading.local):
    """Caches of compiled LMIs, one per thread: solves mutate their Parameters and solver state."""

    def __init__(self) -> None:
        self.lmis: dict[tuple[str, str], _ScalingLMI | _NativeLMI] = {}


_THREAD = _PerThread()

#: solvers of the scaling LMI: the built-in dense barrier method and CVXPY's conic solvers
SOLVERS: tuple[str, ...] = ("native", "CLARABEL", "SCS", "CVXOPT")


def _solver_name(solver: str | None) -> str:
    if solver is None:
        return "native"
    for name in SOLVERS:
        if str(solver).lower() == name.lower():
            if name != "native":
                import cvxpy as cp

                if name not in cp.installed_solvers():
                    raise InputError(f"solver {name}: not installed (installed: native, "
                                     f"{', '.join(x for x in SOLVERS[1:] if x in cp.installed_solvers())})")
            return name
    raise InputError(f"solver: expected one of {', '.join(SOLVERS)}, got {solver!r}")


def _lmi_for(s: BlockStructure, solver: str = "native") -> _ScalingLMI | _NativeLMI:
    """The LMI step for ``s``: ``"native"``, a CVXPY solver name, or ``"polish"`` (no trust region)."""
    kind = solver if solver in ("native", "polish") else "cvxpy"
    key = (str(s), kind)
    cache = _THREAD.lmis
    if key not in cache:
        if kind == "native":
            cache[key] = _NativeLMI(s)
        elif kind == "polish":
            cache[key] = _ScalingLMI(s, dfloor=_POLISH_DFLOOR, gbound=_POLISH_GBOUND)
        else:
            cache[key] = _ScalingLMI(s)
    return cache[key]


#: the polish runs up to this size of Delta: beyond it CVXPY's compilation alone takes seconds
#: (25 s for the r8 f9x7 band structure of the feed pump); the trust-region iteration's value stands
POLISH_MAX_SIZE = 12
#: the polish step (Clarabel, balanced coordinates) allows D blocks down to this (trace(D) = P) and |G| to that
_POLISH_DFLOOR, _POLISH_GBOUND = 1e-9, 1e9


def _polish(M: np.ndarray, run: _Run, balanced: Scalings, rtol: float, max_solves: int) -> _Run:
    """Dinkelbach steps without a trust region, solved by Clarabel in the balanced coordinates.

    Where the sup of the bound sits at a singular D (a repeated real block whose scaling wants a
    null direction), the trust-region steps of the native solver converge linearly and then stall
    in ill-conditioned coordinates. One interior-point solve in the balanced coordinates reaches
    condition numbers of 1e8 safely; each step is re-verified like every other.
    """
    s = balanced.structure
    lmi = _lmi_for(s, "polish")
    best, best_value, best_cert = run.scalings, run.value, run.certificate
    history, solves, solve_time = list(run.history), run.solves, run.solve_time
    converged = run.converged
    Mb, _ = balanced.normalised(M)
    for _ in range(max_solves):
        # the Dinkelbach step at t = best^2, posed in the balanced coordinates (an interior-point
        # method needs no starting point, so the ill-conditioned current coordinates are not used)
        inner, sv, st = lmi.solve(Mb / best_value, 1.0, solver="CLARABEL")
        solves += 1
        solve_time += st
        if inner is None:
            break
        inner = Scalings(s, inner.d, tuple(None if g is None else g * best_value for g in inner.g))
        try:
            cand = _compose(balanced, inner)
        except np.linalg.LinAlgError:
            break
        value, cert = _estimate(M, cand)
        if not value < best_value:
            break
        improvement = (best_value - value) / best_value
        best, best_value, best_cert = cand, value, cert
        history.append(value)
        if improvement < rtol or sv > -rtol:
            converged = True
            break
    return _Run(best, best_value, best_cert, history, solves, solve_time, converged)


def _compose(outer: Scalings, inner: Scalings) -> Scalings:
    """Scalings of ``M`` from ``outer`` (current coordinates) and ``inner`` (found in them).

    With ``Mt = R M R^-1`` (``R = D_outer^(1/2)``), inner ``(d, g)`` on ``Mt`` equal
    ``(R d R, R g R)`` on ``M``.
    """
    roots, _ = outer.half_powers()

    def herm(x: np.ndarray) -> np.ndarray:
        return 0.5 * (x + x.conj().T)

    d = tuple(herm(r @ di @ r) for r, di in zip(roots, inner.d))
    g = tuple(None if gi is None else herm(r @ gi @ r) for r, gi in zip(roots, inner.g))
    return Scalings(outer.structure, d, g)


def _g_norm(s: BlockStructure, Gt: np.ndarray) -> float:
    """Largest spectral norm of the G blocks (the solvers bound each block's spectral norm)."""
    out = 0.0
    for b, rs, cs in zip(s, s.row_slices(), s.col_slices()):
        if b.kind == "real":
            out = max(out, float(np.linalg.norm(Gt[rs, cs], 2)))
    return out


THETAS = (1.0, 0.3, 0.1)  # steps tried along the segment to a solve's solution (longer ones stall)
#: largest eigenvalue ratio of one D block in a warm start
_WARM_COND = 1e3


def _check_options(rtol: float, max_solves: int) -> None:
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.floating)) or not 0 < rtol < 1:
        raise InputError(f"rtol: expected a number in (0, 1), got {rtol!r}")
    if isinstance(max_solves, bool) or not isinstance(max_solves, (int, np.integer)) or max_solves < 1:
        raise InputError(f"max_solves: expected an integer >= 1, got {max_solves!r}")


def _conditioned(sc: Scalings) -> Scalings:
    """A warm start with every D block's eigenvalue ratio clipped to ``_WARM_COND``.

    A chain of warm starts (a frequency sweep) can drive a repeated block's D towards singular,
    where the sup of the bound sits at a neighbouring point; at the next point those coordinates
    are too badly conditioned for any solver. Any D > 0 is valid: this only moves the start.
    """
    d = []
    for x in sc.d:
        if x.shape[0] == 1:
            d.append(x)
            continue
        w, V = np.linalg.eigh(0.5 * (x + x.conj().T))
        w = np.maximum(w, w.max() / _WARM_COND)
        d.append((V * w) @ V.conj().T)
    return Scalings(sc.structure, tuple(d), sc.g)


def _towards(s: BlockStructure, Gt: np.ndarray, inner: Scalings, theta: float) -> Scalings:
    """``(1 - theta) (I, Gt) + theta inner``: a point of the segment from the current scaling."""
    d = tuple((1 - theta) * np.eye(x.shape[0]) + theta * x for x in inner.d)
    g = tuple(None if x is None else (1 - theta) * Gt[rs, cs] + theta * x
              for x, rs, cs in zip(inner.g, s.row_slices(), s.col_slices()))
    return Scalings(s, d, g)


@dataclass(eq=False)
class _Run:
    """One Dinkelbach run of :func:`_iterate`."""

    scalings: Scalings
    value: float
    certificate: float
    history: list[float]
    solves: int
    solve_time: float
    #: True when the run stopped because no scaling does better (to rtol), False when it stopped
    #: on a failed solve or a step that did not certify an improvement (a stall)
    converged: bool


def _iterate(M: np.ndarray, lmi: _ScalingLMI | _NativeLMI, start: Scalings, rtol: float, max_solves: int,
             solver: str = "native") -> _Run:
    """Dinkelbach-type iteration of LMI solves from ``start``."""
    best = start
    best_value, best_cert = _estimate(M, best)
    history = [best_value]
    solves, solve_time, stalls = 0, 0.0, 0
    converged, small, prev = False, 0, 0.0
    while solves < max_solves and 0 < best_value < math.inf:
        Mt, Gt = best.normalised(M)
        t = best_value**2
        # solve for Mt / beta at t = 1 (so that solver tolerances and the D, G bounds do not depend on
        # the size of M), then scale back: G = beta * G_n and s = t * s_n
        args = (Mt / best_value, 1.0, _g_norm(best.structure, Gt) / best_value, Gt / best_value)
        inner, sv, st = lmi.solve(*args) if solver == "native" else lmi.solve(*args, solver=solver)
        solves += 1
        solve_time += st
        if inner is None:
            stalls += 1
            if stalls >= 2:
                break
            continue
        inner = Scalings(inner.structure, inner.d, tuple(None if g is None else g * best_value for g in inner.g))
        sv *= t
        value, cand, cert = math.inf, None, math.nan
        # the step from the current point (D = I, G = Gt) to the solution: every point of the segment
        # improves on the current one in exact arithmetic; when the end point is too badly conditioned to
        # be certified (huge G, D at its bound), a shorter step often is
        for theta in THETAS if solver == "native" else (1.0,):
            step = inner if theta == 1.0 else _towards(best.structure, Gt, inner, theta)
            try:
                c_try = _compose(best, step)
            except np.linalg.LinAlgError:
                continue
            v_try, cert_try = _estimate(M, c_try)
            if v_try < value:
                value, cand, cert = v_try, c_try, cert_try
            if value < best_value and theta <= 1.0:
                break
        if cand is None or not value < best_value:
            # the solve itself found nothing better: converged; a positive s (worse than the current
            # point, which is feasible with s <= 0) is a failed solve: stalled
            converged = abs(sv) <= rtol * t
            break
        improvement = (best_value - value) / best_value
        best, best_value, best_cert = cand, value, cert
        history.append(value)
        if sv > -rtol * t:  # the solve found no scaling that does better (to rtol)
            converged = sv <= rtol * t
            break
        if improvement < rtol:  # a short step (the full one did not certify): stalled after three
            small += 1
            if small >= 3:
                break
            continue
        small = 0
        # Dinkelbach converges superlinearly once the trust region is inactive: when the improvements
        # shrink like r_{k+1} ~ r_k^2 / r_{k-1} and the predicted next one is below rtol, stop
        if solver == "native" and not lmi.trust_active and prev and improvement < 1e-4 and (
                improvement**2 / prev < 0.1 * rtol):
            converged = True
            break
        prev = improvement
    return _Run(best, best_value, best_cert, history, solves, solve_time, converged)


# ----------------------------------------------------------------------------- public
@with_single_blas_thread
def mu_upper_bound(
    M: np.ndarray,
    structure: BlockStructure | str | Any,
    *,
    rtol: float = 1e-7,
    max_solves: int = 30,
    initial: Scalings | None = None,
    solver: str | None = None,
) -> MuUpperBound:
    """Certified upper bound of ``mu_Delta(M)`` with D, G scalings.

    Parameters
    ----------
    M : array_like, shape ``structure.matrix_shape``
        Complex matrix.
    structure : BlockStructure, str or BLK array
        Block structure of ``Delta`` (``"r1 r1 f2 c1 c1"``, or mussv's BLK).
    rtol : float
        Stop when a solve improves the verified bound by less than ``rtol`` (relative).
    max_solves : int
        Upper limit on convex solves.
    initial : Scalings, optional
        Warm start (e.g. the previous D-K iterate or a neighbouring speed).
    solver : {None, "native", "CLARABEL", "SCS", "CVXOPT"}
        Solver of each LMI step. ``None`` or ``"native"``: the built-in dense barrier
        method (numpy; falls back to Clarabel through CVXPY if it makes no progress);
        otherwise the named CVXPY solver on the compiled (DPP) problem. Whatever the
        solver, the bound is the one its scalings prove in numpy.

    Returns
    -------
    MuUpperBound
        ``value`` is proved by the returned scalings (re-verified in numpy). If no
        scaling verifies, ``status == "trivial"`` and ``value = sigma_max(M)``.

    Examples
    --------
    >>> import numpy as np
    >>> M = np.array([[1.0, 2.0], [0.5, 1.0]])
    >>> ub = mu_upper_bound(M, "c1 c1")       # two complex scalars: D-scaling is exact here
    >>> round(ub.value, 6), ub.verified, ub.status
    (2.0, True, 'verified')
    >>> round(mu_upper_bound(M, "f2").value, 4)  # one full block: sigma_max
    2.5
    """
    t_start = time.perf_counter()
    name = _solver_name(solver)
    _check_options(rtol, max_solves)
    s = BlockStructure.coerce(structure)
    M = s.check_matrix(M)
    if not np.all(np.isfinite(M)):
        raise InputError("M: every entry must be finite (got NaN or inf)")
    amax = float(np.abs(M).max(initial=0.0))
    if amax > 2.0**300 or 0.0 < amax < 2.0**-300:
        # mu(c M) = |c| mu(M) with D unchanged and G scaled by c: solve for M / 2^k (exact), scale back;
        # the certificate stays that of M / 2^k (its LMI for M would be 4^k times larger, beyond range)
        k = math.frexp(amax)[1]
        ub = mu_upper_bound(M * 2.0**-k, s, rtol=rtol, max_solves=max_solves, initial=initial, solver=solver)
        sc = ub.scalings
        sc = Scalings(s, sc.d, tuple(None if g is None else g * 2.0**k for g in sc.g))
        return MuUpperBound(math.ldexp(ub.value, k), sc, ub.certificate, ub.status, ub.solves,
                            ub.solve_time, time.perf_counter() - t_start,
                            tuple(math.ldexp(h, k) for h in ub.history))
    smax = float(np.linalg.norm(M, 2)) if M.size else 0.0
    trivial = Scalings.identity(s)
    if smax == 0.0:
        return MuUpperBound(0.0, trivial, 0.0, "exact", 0, 0.0, time.perf_counter() - t_start, (0.0,))
    if len(s) == 1 and s.blocks[0].kind == "full":
        value, cert = certify_scalings(M, trivial)
        return MuUpperBound(value, trivial, cert, "exact", 0, 0.0, time.perf_counter() - t_start,
                            (value,))
    lmi = _lmi_for(s, name)
    balanced = _balanced_scalings(M, s)
    warm = initial is not None and str(initial.structure) == str(s)
    runs = [_iterate(M, lmi, _conditioned(initial) if warm else balanced, rtol, max_solves, name)]
    if warm and not runs[0].converged:
        # a warm start (scalings of a neighbouring problem, possibly nearly singular there) that
        # stalls is not evidence of anything: start again from the balanced scaling, keep the better
        runs.append(_iterate(M, lmi, balanced, rtol, max_solves, name))
    if name == "native" and all(len(r.history) <= 1 for r in runs):
        # the barrier method made no verified progress at all: let Clarabel try
        runs.append(_iterate(M, _lmi_for(s, "CLARABEL"), balanced, rtol, max_solves, "CLARABEL"))
    top = min(runs, key=lambda r: r.value)
    if name == "native" and not top.converged and s.has_real and s.delta_shape[0] <= POLISH_MAX_SIZE:
        i = next(k for k, r in enumerate(runs) if r is top)  # (dataclass == would compare arrays)
        runs[i] = top = _polish(M, top, balanced, rtol, 4)
    best = top.scalings
    history = [v for r in runs for v in r.history]
    solves = sum(r.solves for r in runs)
    solve_time = sum(r.solve_time for r in runs)
    # the one rigorous check of this bound: the floating-point value of the iteration becomes a proof
    best_value, best_cert = certify_scalings(M, best) if np.isfinite(top.value) else (math.inf, math.nan)
    if history and math.isfinite(best_value):
        history[-1] = best_value  # the last entry is the proved value (the others are estimates)
    if not np.isfinite(best_value) or best_value >= smax:
        value, cert = certify_scalings(M, trivial)  # D = I, G = 0: sigma_max(M), always valid
        return MuUpperBound(value, trivial, cert, "trivial", solves, solve_time,
                            time.perf_counter() - t_start, tuple(history))
    return MuUpperBound(best_value, best, best_cert, "verified", solves, solve_time,
                        time.perf_counter() - t_start, tuple(history))


