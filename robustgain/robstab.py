r"""Robust stability of an uncertain LTI system, certified over every frequency.

The system is ``x' = A(Delta) x`` with

    A(Delta) = A0 + B_d Delta (I - D_dd Delta)^-1 C_d,     Delta = diag(delta_i I_{r_i}),

``delta_i`` the normalised parameters (``|delta_i| <= 1`` on the uncertainty box). Since

    det(sI - A(Delta)) = det(sI - A0) det(I - M(s) Delta) / det(I - D_dd Delta),
    M(s) = D_dd + C_d (sI - A0)^-1 B_d,

a pole can only reach the imaginary axis as ``Delta`` grows from 0 (nominal stable) if
``det(I - M(j w) Delta) = 0`` for some real ``w`` or ``det(I - D_dd Delta) = 0`` (a pole
through infinity, which is ``w = infinity``). The robust stability margin -- the largest
``k`` such that every plant with ``|delta_i| <= k`` is stable -- is therefore
``1 / sup_{w in [0, inf]} mu(M(j w))`` (both signs of ``w`` when the matrices are complex).

Certificate over every frequency
--------------------------------
At a frequency ``w_c`` the D, G scalings of :func:`robustgain.mu.mu_upper_bound` prove
``lambda_max(X(Mt_c)) <= beta_c^2`` for the normalised LMI ``X(Mt) = Mt^H Mt + j(Gt Mt -
Mt^H Gt^H)``, ``Mt = D_L^(1/2) M D_R^(-1/2)``. For ``|w - w_c| <= h``,

    Mt(w) - Mt(w_c) = -j (w - w_c) Cs (I + j (w - w_c) R)^-1 Bs,
    R = (j w_c I - A0)^-1,  Cs = D_L^(1/2) C_d R,  Bs = R B_d D_R^(-1/2),

so ``||Mt(w) - Mt(w_c)|| <= e = h ||Cs|| ||Bs|| / (1 - h ||R||)`` (Neumann series, when
``h ||R|| < 1``), and the same scalings prove, for the whole interval,

    mu(M(j w)) <= sqrt(beta_c^2 + 2 e (||Mt_c|| + ||Gt_c||) + e^2).

Each grid interval ``[a, b]`` is covered by its two halves, each bounded from its end
point. Where that is not enough, the frequency itself becomes a repeated real parameter:
``w = w_c + r theta`` gives ``M(j w) = F_u(N, theta I_n)`` exactly (:func:`interval_matrix`;
the tail ``w >= W`` in ``u = 1/w``, :func:`tail_matrix`, which includes ``w = infinity``),
and ``mu`` of ``N`` with the structure ``r<n>`` plus the blocks, the frequency channel
scaled by the level ``gamma``, below ``gamma`` proves ``mu(M(j w)) < gamma`` on the whole
interval. Intervals that prove neither are halved (the midpoint gets its own mu bound);
the lower bound of the augmented problem returns a destabilising ``(w, Delta)`` where a
real-mu peak falls between grid points. The certified margin is ``1 / gamma``: a verified
lower bound of the true margin. Norms are computed in floating point and inflated by a
relative ``1e-9``.

Upper end of the margin
-----------------------
The destabilising parameters come from :func:`robustgain.mu.mu_lower_bound` at the
frequencies of the largest upper bounds (and, if it finds none -- real-only structures
have a discontinuous mu -- from rays through random vertices of the box). Along the ray
through the candidate, the first ``t`` with ``max Re eig A(t Delta) = 0`` is found by
bisection: a plant with a pole on the imaginary axis, so the true margin is at most
``t``. The frequency of that pole is reported.

Decay rate
----------
All poles lie left of ``-sigma`` for every plant of the box iff ``A0 + sigma I`` (same
``B_d, C_d, D_dd``) has margin above 1. :func:`decay_rate` bisects on ``sigma`` with the
interval certificate and compares with sampled plants.

Examples
--------
>>> import numpy as np
>>> from robustgain.uncertainty import RealParameter
>>> a = RealParameter("a", 1.0, 0.5, 1.5)
>>> sys = from_state_space(np.array([[-1.0, 2.0], [-2.0, -1.0]]), [(a, {"A": [[0.0, 0.0], [0.0, 1.0]]})])
>>> res = robust_stability(sys)
>>> res.margin <= 4.0 <= res.margin_upper      # exact: a pole pair crosses at a - 1 = 2 = 4 half-widths
True
>>> round(res.worst_frequency, 6)              # at w = sqrt(3)
1.732051
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robustgain.errors import InputError, ParameterError
from robustgain.mu import Scalings, certify_scalings, mu_lower_bound, mu_upper_bound
from robustgain.uncertainty import Block, BlockStructure, ComplexParameter, RealParameter

__all__ = [
    "DecayRate",
    "Parametric",
    "RobustStability",
    "SampledCheck",
    "UncertainStateSpace",
    "constant",
    "decay_rate",
    "from_state_space",
    "parameter",
    "robust_stability",
    "sample_check",
    "uncertain_state_space",
]

_INFLATE = 1e-9  # relative inflation of floating-point norm bounds


# ============================================================================ LFT algebra
@dataclass(frozen=True, eq=False)
class Parametric:
    """A matrix rational in named parameters, as an upper LFT in normalised channels.

    ``X(Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12`` with
    ``Delta = diag(delta_{labels[k]})``: channel ``k`` carries the normalised parameter
    ``labels[k]`` (``p = center + radius delta``). Sums, products, inverses and block
    assembly are exact LFT operations; :func:`uncertain_state_space` groups the channels
    of each parameter into one repeated block.

    Examples
    --------
    >>> from robustgain.uncertainty import RealParameter
    >>> m = parameter(RealParameter("m", 2.0, 1.0, 3.0))
    >>> x = (m * np.eye(2)).inv() @ np.array([[1.0], [2.0]])
    >>> [round(float(v), 12) for v in x.at({"m": 2.5}).ravel()]
    [0.4, 0.8]
    """

    M11: np.ndarray
    M12: np.ndarray
    M21: np.ndarray
    M22: np.ndarray
    labels: tuple[str, ...]
    params: Mapping[str, Any] = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        return self.M22.shape

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _lift(x: Any) -> Parametric:
        if isinstance(x, Parametric):
            return x
        return constant(x)

    def _merged(self, other: Parametric) -> dict[str, Any]:
        out = dict(self.params)
        for k, v in other.params.items():
            if k in out and out[k] != v:
                raise ParameterError(f"parameter {k!r}: two different definitions in one expression")
            out[k] = v
        return out

    # ------------------------------------------------------------------ algebra
    def __add__(self, other: Any) -> Parametric:
        o = self._lift(other)
        if o.shape != self.shape:
            raise InputError(f"parametric sum: shapes {self.shape} and {o.shape} differ")
        n1, n2 = len(self.labels), len(o.labels)
        M11 = np.zeros((n1 + n2, n1 + n2), complex)
        M11[:n1, :n1], M11[n1:, n1:] = self.M11, o.M11
        return Parametric(M11, np.vstack([self.M12, o.M12]), np.hstack([self.M21, o.M21]),
                          self.M22 + o.M22, self.labels + o.labels, self._merged(o))

    __radd__ = __add__

    def __neg__(self) -> Parametric:
        return Parametric(self.M11, self.M12, -self.M21, -self.M22, self.labels, self.params)

    def __sub__(self, other: Any) -> Parametric:
        return self + (-self._lift(other))

    def __rsub__(self, other: Any) -> Parametric:
        return self._lift(other) + (-self)

    def __matmul__(self, other: Any) -> Parametric:
        X, Y = self, self._lift(other)
        if X.shape[1] != Y.shape[0]:
            raise InputError(f"parametric product: shapes {X.shape} and {Y.shape} do not chain")
        n1, n2 = len(X.labels), len(Y.labels)
        M11 = np.zeros((n1 + n2, n1 + n2), complex)
        M11[:n1, :n1] = X.M11
        M11[:n1, n1:] = X.M12 @ Y.M21
        M11[n1:, n1:] = Y.M11
        M12 = np.vstack([X.M12 @ Y.M22, Y.M12])
        M21 = np.hstack([X.M21, X.M22 @ Y.M21])
        return Parametric(M11, M12, M21, X.M22 @ Y.M22, X.labels + Y.labels, X._merged(Y))

    def __rmatmul__(self, other: Any) -> Parametric:
        return self._lift(other) @ self

    def __mul__(self, other: Any) -> Parametric:
        """Scalar times matrix: a 1 x 1 parametric times a matrix, or a number times this."""
        if isinstance(other, Parametric):
            if self.shape == (1, 1):
                return other.kron_scalar(self)
            if other.shape == (1, 1):
                return self.kron_scalar(other)
            raise InputError("parametric '*': one factor must be 1 x 1 (use @ for products)")
        K = np.asarray(other, dtype=complex)
        if K.ndim == 0:
            return Parametric(self.M11, self.M12, self.M21 * K, self.M22 * K, self.labels, self.params)
        if self.shape != (1, 1):
            raise InputError("parametric '*' with a matrix: the parametric factor must be 1 x 1")
        return constant(K).kron_scalar(self)

    __rmul__ = __mul__

    def kron_scalar(self, s: Parametric) -> Parametric:
        """``s * self`` for a 1 x 1 parametric ``s``: ``L (s I_r) R self`` with ``self``'s constant
        part factored ``L R`` when ``self`` is constant, else ``(s I_n) @ self``."""
        if s.shape != (1, 1):
            raise InputError("kron_scalar: expected a 1 x 1 parametric factor")
        if not self.labels:  # constant matrix K = L R, rank r: r copies of s
            L, R = _factor(self.M22)
            r = L.shape[1]
            if r == 0:
                return constant(np.zeros(self.shape))
            return constant(L) @ s.repeat(r) @ constant(R)
        return s.repeat(self.shape[0]) @ self

    def repeat(self, r: int) -> Parametric:
        """``s I_r`` for a 1 x 1 parametric ``s``."""
        if self.shape != (1, 1):
            raise InputError("repeat: expected a 1 x 1 parametric")
        eye = np.eye(r)
        return Parametric(np.kron(self.M11, eye), np.kron(self.M12, eye), np.kron(self.M21, eye),
                          np.kron(self.M22, eye), tuple(lab for lab in self.labels for _ in range(r)),
                          self.params)

    def inv(self) -> Parametric:
        """``X^-1`` (needs ``X`` invertible at the centre of the box)."""
        if self.shape[0] != self.shape[1]:
            raise InputError(f"parametric inverse: expected a square matrix, got {self.shape}")
        try:
            Di = np.linalg.inv(self.M22)
        except np.linalg.LinAlgError:
            raise InputError("parametric inverse: the matrix is singular at the centre of the box") from None
        if np.linalg.cond(self.M22) > 1e12:
            raise InputError("parametric inverse: the matrix is nearly singular at the centre of the box")
        return Parametric(self.M11 - self.M12 @ Di @ self.M21, self.M12 @ Di, -Di @ self.M21, Di,
                          self.labels, self.params)

    def embed(self, shape: tuple[int, int], row: int, col: int) -> Parametric:
        """This matrix placed at ``(row, col)`` of a zero matrix of ``shape``."""
        n, m = self.shape
        P = np.zeros((shape[0], n))
        P[row:row + n, :] = np.eye(n)
        Q = np.zeros((m, shape[1]))
        Q[:, col:col + m] = np.eye(m)
        return constant(P) @ self @ constant(Q)

    # ------------------------------------------------------------------ evaluation
    def delta(self, values: Mapping[str, complex] | None = None) -> np.ndarray:
        """Channel values (normalised) at physical parameter values (nominal if absent)."""
        values = dict(values or {})
        for k in values:
            if k not in self.params:
                raise ParameterError(f"unknown parameter {k!r}; expected one of {sorted(self.params)}")
        out = []
        for lab in self.labels:
            p = self.params[lab]
            v = values.get(lab, p.nominal)
            out.append(_normalise(p, v))
        return np.array(out, dtype=complex)

    def at(self, values: Mapping[str, complex] | None = None) -> np.ndarray:
        """The matrix at physical parameter values."""
        if not self.labels:
            return self.M22.copy()
        d = self.delta(values)
        W = np.linalg.solve(np.eye(len(d)) - self.M11 * d[None, :], self.M12)
        return self.M22 + (self.M21 * d[None, :]) @ W


def _normalise(p: Any, v: complex) -> complex:
    if isinstance(p, RealParameter):
        return complex(p.normalise(float(np.real(v))))
    return (complex(v) - p.nominal) / p.radius if p.radius else 0.0


def _factor(K: np.ndarray, rtol: float = 1e-13) -> tuple[np.ndarray, np.ndarray]:
    """Rank factorisation ``K = L R`` (SVD)."""
    K = np.asarray(K, dtype=complex)
    if K.size == 0:
        return np.zeros((K.shape[0], 0)), np.zeros((0, K.shape[1]))
    U, s, Vh = np.linalg.svd(K)
    r = int((s > rtol * max(s[0], 1e-300)).sum()) if s.size and s[0] > 0 else 0
    sq = np.sqrt(s[:r])
    return U[:, :r] * sq, sq[:, None] * Vh[:r]


def constant(K: Any) -> Parametric:
    """A constant matrix as a :class:`Parametric` (no channels)."""
    K = np.atleast_2d(np.asarray(K, dtype=complex))
    if K.ndim != 2 or not np.all(np.isfinite(K)):
        raise InputError("constant matrix: expected a finite 2-D array")
    n, m = K.shape
    return Parametric(np.zeros((0, 0), complex), np.zeros((0, m), complex), np.zeros((n, 0), complex), K, ())


def parameter(p: RealParameter | ComplexParameter) -> Parametric:
    """The 1 x 1 parametric ``p = center + radius delta`` of an uncertain parameter.

    A real parameter of zero radius is a constant.
    """
    if not isinstance(p, RealParameter | ComplexParameter):
        raise ParameterError(f"parameter: expected a RealParameter or ComplexParameter, got {type(p).__name__}")
    c, r = (p.center, p.radius) if isinstance(p, RealParameter) else (p.nominal, p.radius)
    if r == 0:
        return constant([[c]])
    return Parametric(np.zeros((1, 1), complex), np.ones((1, 1), complex), np.full((1, 1), r, complex),
                      np.full((1, 1), c, complex), (p.name,), {p.name: p})


# ============================================================================ the system
@dataclass(frozen=True, eq=False)
class UncertainStateSpace:
    """``x' = A(Delta) x``, ``A(Delta) = A0 + B_d Delta (I - D_dd Delta)^-1 C_d``.

    Attributes
    ----------
    A0 : ndarray (n, n)
        State matrix at the centre of the box (``Delta = 0``).
    Bd, Cd, Ddd : ndarray
        The uncertainty channels.
    structure : BlockStructure
        One repeated block per parameter (real: ``r<k>``, complex: ``c<k>``).
    parameters : tuple
        The parameter of each block.
    """

    A0: np.ndarray
    Bd: np.ndarray
    Cd: np.ndarray
    Ddd: np.ndarray
    structure: BlockStructure
    parameters: tuple[Any, ...]

    @property
    def n(self) -> int:
        return self.A0.shape[0]

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    @property
    def is_real(self) -> bool:
        """True if every matrix is real and every block real: ``mu(M(-jw)) = mu(M(jw))``."""
        return bool(all(np.abs(np.imag(X)).max(initial=0.0) == 0 for X in (self.A0, self.Bd, self.Cd, self.Ddd))
                    and all(b.kind == "real" for b in self.structure))

    def shifted(self, sigma: float) -> UncertainStateSpace:
        """The system ``A(Delta) + sigma I`` (poles moved right by ``sigma``)."""
        return UncertainStateSpace(self.A0 + sigma * np.eye(self.n), self.Bd, self.Cd, self.Ddd,
                                   self.structure, self.parameters)

    def delta_of(self, values: Mapping[str, complex] | None = None) -> np.ndarray:
        """Structured ``Delta`` of physical parameter values (nominal for those not given)."""
        values = dict(values or {})
        known = set(self.names)
        for k in values:
            if k not in known:
                raise ParameterError(f"unknown parameter {k!r}; expected one of {sorted(known)}")
        return self.structure.assemble([_normalise(p, values.get(p.name, p.nominal)) for p in self.parameters])

    def values_of(self, delta: np.ndarray) -> dict[str, complex | float]:
        """Physical parameter values of a structured ``Delta``."""
        out: dict[str, complex | float] = {}
        for p, v in zip(self.parameters, self.structure.split(np.asarray(delta))):
            if isinstance(p, RealParameter):
                out[p.name] = float(p.center + p.radius * np.real(v))
            else:
                out[p.name] = complex(p.nominal + p.radius * v)
        return out

    def matrix(self, delta: np.ndarray) -> np.ndarray:
        """``A(Delta)`` for a structured ``Delta`` or a stack ``(k, P, Q)`` of them."""
        D = np.asarray(delta, dtype=complex)
        P = self.structure.delta_shape[0]
        X = np.linalg.solve(np.eye(P) - D @ self.Ddd, D)  # Delta (I - D_dd Delta)^-1 = (I - Delta D_dd)^-1 Delta
        A = self.A0 + self.Bd @ X @ self.Cd
        return A.real if self.is_real else A

    def at(self, values: Mapping[str, complex] | None = None) -> np.ndarray:
        """``A`` at physical parameter values."""
        return self.matrix(self.delta_of(values))

    def nominal_poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.at({}))

    def frequency_matrix(self, w: float) -> np.ndarray:
        """``M(j w) = D_dd + C_d (j w I - A0)^-1 B_d``."""
        return self.Ddd + self.Cd @ np.linalg.solve(1j * w * np.eye(self.n) - self.A0, self.Bd)

    def to_dict(self) -> dict[str, Any]:
        return {"states": self.n, "structure": str(self.structure),
                "parameters": [p.to_dict() for p in self.parameters], "A0": self.A0}


def uncertain_state_space(A: Parametric, E: Parametric | Any | None = None) -> UncertainStateSpace:
    """The uncertain system ``E x' = A x`` (``E`` default identity) from parametric matrices.

    The channels of each parameter are grouped into one repeated block (real parameter:
    ``r<k>``, complex: ``c<k>``); blocks follow the order of first appearance.

    Raises
    ------
    InputError
        If ``A`` is not square or ``E`` singular at the centre.
    """
    if not isinstance(A, Parametric):
        A = constant(A)
    if A.shape[0] != A.shape[1]:
        raise InputError(f"A: expected a square state matrix, got shape {A.shape}")
    if E is not None:
        E = Parametric._lift(E)
        if E.shape != A.shape:
            raise InputError(f"E: expected shape {A.shape}, got {E.shape}")
        A = E.inv() @ A
    order: list[str] = []
    for lab in A.labels:
        if lab not in order:
            order.append(lab)
    perm = [k for name in order for k, lab in enumerate(A.labels) if lab == name]
    blocks, params = [], []
    for name in order:
        p = A.params[name]
        r = sum(1 for lab in A.labels if lab == name)
        blocks.append(Block("real" if isinstance(p, RealParameter) else "complex", r, r))
        params.append(p)
    if not blocks:
        raise InputError("uncertain system: no uncertain parameter enters the state matrix")
    idx = np.array(perm)
    real = all(np.abs(np.imag(X)).max(initial=0.0) == 0 for X in (A.M11, A.M12, A.M21, A.M22))
    n = A.shape[0]
    G = np.block([[A.M11[np.ix_(idx, idx)], A.M12[idx, :]], [A.M21[:, idx], A.M22]])
    sizes = _reduce_channels(G, [b.rows for b in blocks], n)
    G, sizes = sizes
    keep = [(b, p, r) for b, p, r in zip(blocks, params, sizes) if r > 0]
    if not keep:
        raise InputError("uncertain system: no uncertain parameter enters the state matrix")
    P = sum(sizes)
    cast = (lambda X: np.real(X).copy()) if real else (lambda X: X)
    return UncertainStateSpace(cast(G[P:, P:]), cast(G[P:, :P]), cast(G[:P, P:]), cast(G[:P, :P]),
                               BlockStructure(tuple(Block(b.kind, r, r) for b, _, r in keep)),
                               tuple(p for _, p, _ in keep))


def _reduce_channels(G: np.ndarray, sizes: list[int], n: int, rtol: float = 1e-11
                     ) -> tuple[np.ndarray, list[int]]:
    """Remove linearly dependent channels of each repeated block (exact for scalar blocks).

    ``G = [[D_dd, C_d], [B_d, A0]]`` (channels first). If the rows of block ``i`` factor as
    ``L R`` with fewer rows, ``z_i = L zhat_i`` and ``w_i = delta_i z_i = L (delta_i zhat_i)``:
    the block keeps ``rank`` channels, ``G <- Pi_r G Pi_c`` with ``L^+`` on its rows and ``L`` on
    its columns; the same for dependent columns. Repeated until nothing changes.
    """
    sizes = list(sizes)
    G = np.asarray(G, dtype=complex)
    changed = True
    while changed:
        changed = False
        for i in range(len(sizes)):
            for side in ("rows", "cols"):
                off = sum(sizes[:i])
                S = slice(off, off + sizes[i])
                if sizes[i] == 0:
                    continue
                part = G[S, :] if side == "rows" else G[:, S].conj().T
                U, s, _ = np.linalg.svd(part, full_matrices=False)
                scale = s[0] if s.size and s[0] > 0 else 0.0
                rank = int((s > rtol * scale).sum()) if scale > 0 else 0
                if rank == sizes[i]:
                    continue
                Ur = U[:, :rank]  # rows: z_i = Ur zhat_i; columns: G[:, S] = (G[:, S] Ur) Ur^H
                left_blk, right_blk = Ur.conj().T, Ur
                total = G.shape[0]
                keep_before, keep_after = np.arange(0, off), np.arange(off + sizes[i], total)
                m_new = total - sizes[i] + rank
                Pr = np.zeros((m_new, total), complex)
                Pc = np.zeros((total, m_new), complex)
                Pr[np.arange(off), keep_before] = 1.0
                Pc[keep_before, np.arange(off)] = 1.0
                Pr[off:off + rank, S] = left_blk
                Pc[S, off:off + rank] = right_blk
                tail = np.arange(off + rank, m_new)
                Pr[tail, keep_after] = 1.0
                Pc[keep_after, tail] = 1.0
                G = Pr @ G @ Pc
                sizes[i] = rank
                changed = True
    return G, sizes


def _state_matrix(system: Any) -> np.ndarray:
    """``A`` of a control.StateSpace, a (A, B, C, D) tuple or an array; one-line errors otherwise."""
    try:
        import control
    except ImportError:  # pragma: no cover
        control = None
    if control is not None and isinstance(system, control.TransferFunction):
        num, den = system.num, system.den
        for i in range(len(num)):
            for j in range(len(num[i])):
                if len(np.trim_zeros(np.atleast_1d(num[i][j]), "f")) > len(np.trim_zeros(np.atleast_1d(den[i][j]),
                                                                                         "f")):
                    raise InputError("system: the transfer function is improper (numerator degree above the "
                                     "denominator's); give a proper system or a state-space model")
        system = control.ss(system)
    if control is not None and isinstance(system, control.StateSpace):
        return np.asarray(system.A, dtype=float)
    if isinstance(system, tuple | list) and len(system) == 4 and not np.isscalar(system[0]):
        system = system[0]
    try:
        A = np.asarray(system, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"system: expected a control.StateSpace, an (A, B, C, D) tuple or a square matrix, "
                         f"got {type(system).__name__}") from None
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.size == 0:
        raise InputError(f"system: expected a square state matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise InputError("system: the state matrix contains NaN or infinite entries")
    return A


def from_state_space(system: Any, terms: Sequence[tuple[RealParameter | ComplexParameter, Mapping[str, Any]]],
                     ) -> UncertainStateSpace:
    """Uncertain system from a nominal model and parameters entering ``A`` (and ``E``) affinely.

    ``E(p) x' = A(p) x`` with ``A(p) = A_nom + sum_i (p_i - nominal_i) dA_i`` and
    ``E(p) = I + sum_i (p_i - nominal_i) dE_i``; ``E`` makes the dependence rational
    (e.g. a mass: ``m x'' = ...``).

    Parameters
    ----------
    system : control.StateSpace, (A, B, C, D) tuple or ndarray
        The nominal model (only ``A`` matters for stability).
    terms : sequence of (parameter, dict)
        ``{"A": dA, "E": dE}`` (either or both) per unit change of the parameter.

    Raises
    ------
    InputError
        Improper or non-state-space input, wrong shapes, unknown keys.
    """
    A_nom = _state_matrix(system)
    n = A_nom.shape[0]
    A: Parametric = constant(A_nom)
    E: Parametric = constant(np.eye(n))
    has_e = False
    seen = set()
    for entry in terms:
        if not (isinstance(entry, tuple | list) and len(entry) == 2):
            raise InputError("terms: expected (parameter, {'A': dA, 'E': dE}) pairs")
        par, mats = entry
        if not isinstance(par, RealParameter | ComplexParameter):
            raise ParameterError(f"terms: expected a RealParameter or ComplexParameter, got {type(par).__name__}")
        if par.name in seen:
            raise ParameterError(f"parameter {par.name!r} given twice")
        seen.add(par.name)
        unknown = set(mats) - {"A", "E"}
        if unknown:
            raise InputError(f"{par.name}: unknown matrix {sorted(unknown)[0]!r}; expected A or E")
        p = parameter(par) - par.nominal
        for key in ("A", "E"):
            if key not in mats:
                continue
            dM = np.atleast_2d(np.asarray(mats[key], dtype=complex))
            if dM.shape != (n, n):
                raise InputError(f"{par.name}.{key}: expected shape {(n, n)}, got {dM.shape}")
            if not np.all(np.isfinite(dM)):
                raise InputError(f"{par.name}.{key}: contains NaN or infinite entries")
            if key == "A":
                A = A + p * dM
            else:
                E = E + p * dM
                has_e = True
    return uncertain_state_space(A, E if has_e else None)


# ============================================================================ certificate
def _upper(M: np.ndarray, s: BlockStructure, max_solves: int, initial: Scalings | None = None,
           goal: float | None = None) -> tuple[float, Scalings | None, list[Scalings]]:
    """Smallest certified upper bound of ``mu_s(M)`` from two starts (each proved by its scalings).

    With real blocks the D, G iteration can stall far above the bound that D alone gives; the
    second start takes the D scalings of the complex relaxation (G = 0) and improves G from
    there. ``goal``: stop as soon as a bound below it is proved. Also returns every verified
    scaling found (the interval bounds try each).
    """
    up = mu_upper_bound(M, s, initial=initial, max_solves=max_solves)
    best, sc = float(up.value), (up.scalings if up.status == "verified" else None)
    found = [sc] if sc is not None else []
    if not s.has_real or (goal is not None and best < goal) or best == 0.0:
        return best, sc, found
    cs = BlockStructure(tuple(Block("complex", b.rows, b.cols) if b.kind == "real" else b for b in s))
    uc = mu_upper_bound(M, cs, max_solves=max_solves)
    g0 = tuple(np.zeros((b.rows, b.rows), complex) if b.kind == "real" else None for b in s)
    start = Scalings(s, uc.scalings.d, g0)  # D of the relaxation, G = 0: valid for the real structure too
    found.append(start)
    if uc.value < best:
        best, sc = float(uc.value), start
    if goal is not None and best < goal:
        return best, sc, found
    try:
        ur = mu_upper_bound(M, s, initial=start, max_solves=max_solves)
    except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - defensive
        return best, sc, found
    if ur.status == "verified":
        found.append(ur.scalings)
    if ur.value < best:
        best, sc = float(ur.value), (ur.scalings if ur.status == "verified" else sc)
    return best, sc, found


def _herm_power(D: np.ndarray, power: float) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (D + D.conj().T))
    return (V * w**power) @ V.conj().T


@dataclass(frozen=True)
class _Lip:
    """Data of the Lipschitz bound around one frequency (see the module docstring)."""

    beta: float  # bound proved by the scalings at w
    lift: float  # ||Mt|| + ||Gt||
    cs: float  # ||D_L^(1/2) C_d R||
    bs: float  # ||R B_d D_R^(-1/2)||
    r: float  # ||R||, R = (j w I - A0)^-1

    def bound(self, h: float) -> float:
        """Certified bound of mu on ``|w' - w| <= h``."""
        if h <= 0:
            return self.beta
        q = h * self.r
        if not q < 1.0:
            return math.inf
        e = h * self.cs * self.bs / (1.0 - q) * (1 + _INFLATE)
        return math.sqrt(self.beta**2 + 2 * e * self.lift + e * e) * (1 + _INFLATE)


def _lipschitz(sys: UncertainStateSpace, w: float, M: np.ndarray, sc: Scalings | None) -> _Lip | None:
    if sc is None or not math.isfinite(w):
        return None
    try:
        beta, cert = certify_scalings(M, sc)
        if not cert < 0:
            return None
        Mt, Gt = sc.normalised(M)
        R = np.linalg.inv(1j * w * np.eye(sys.n) - sys.A0)
        if not sc.min_d_eigenvalue() > 0:
            return None
        DL = _herm_power(sc.D_left(), 0.5)
        DRi = _herm_power(sc.D_right(), -0.5)
        norm = lambda X: float(np.linalg.norm(X, 2)) * (1 + _INFLATE)  # noqa: E731
        lip = _Lip(float(beta), norm(Mt) + norm(Gt), norm(DL @ sys.Cd @ R), norm(R @ sys.Bd @ DRi), norm(R))
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        return None
    vals = (lip.beta, lip.lift, lip.cs, lip.bs, lip.r)
    return lip if all(math.isfinite(v) for v in vals) else None


def _point_mu(sys: UncertainStateSpace, w: float, warm: Scalings | None, max_solves: int
              ) -> tuple[float, Scalings | None, list[_Lip]]:
    M = sys.Ddd.astype(complex) if math.isinf(w) else sys.frequency_matrix(w)
    value, sc, found = _upper(M, sys.structure, max_solves, initial=warm)
    lips = [lip for lip in (_lipschitz(sys, w, M, f) for f in found) if lip is not None]
    return value, sc, lips


def interval_matrix(sys: UncertainStateSpace, lo: float, hi: float) -> np.ndarray:
    """``N`` with ``M(j w) = F_u(N, theta I_n)`` for ``w = (lo + hi)/2 + theta (hi - lo)/2``, ``|theta| <= 1``.

    Then ``det(I - N diag(theta I_n, Delta)) = det(I - G11 theta) det(I - M(j w) Delta)``;
    ``hi = inf`` gives the tail ``w >= lo`` in ``u = 1/w`` (``lo = -inf``: ``w <= hi``;
    ``lo = -hi = W`` ... see :func:`tail_matrix`).
    """
    n = sys.n
    wc, r = 0.5 * (lo + hi), 0.5 * (hi - lo)
    R = np.linalg.inv(1j * wc * np.eye(n) - sys.A0)
    top = np.hstack([-1j * r * R, R @ sys.Bd])
    bottom = np.hstack([-1j * r * (sys.Cd @ R), sys.Ddd + sys.Cd @ R @ sys.Bd])
    return np.vstack([top, bottom])


def tail_matrix(sys: UncertainStateSpace, u_lo: float, u_hi: float) -> np.ndarray:
    """``N`` with ``M(j w) = F_u(N, theta I_n)`` over ``u = 1/w`` in ``[u_lo, u_hi]`` (``u = 0``: infinity).

    ``M = F_u([[-j A0, B_d], [-j C_d, D_dd]], u I_n)``; shifting ``u = u_c + u_r theta`` gives
    ``[[u_r H X, u_r H B_d], [-j C_d H, D_dd - j u_c C_d H B_d]]``, ``X = -j A0``,
    ``H = (I - u_c X)^-1``.
    """
    n = sys.n
    uc, ur = 0.5 * (u_lo + u_hi), 0.5 * (u_hi - u_lo)
    X = -1j * sys.A0
    H = np.linalg.inv(np.eye(n) - uc * X)
    top = np.hstack([ur * H @ X, ur * H @ sys.Bd])
    bottom = np.hstack([-1j * sys.Cd @ H, sys.Ddd - 1j * uc * sys.Cd @ H @ sys.Bd])
    return np.vstack([top, bottom])


def _balance_theta(N: np.ndarray, n: int) -> np.ndarray:
    """``S N S^-1`` with ``S = diag(s I_n, I)``: same mu (``S`` commutes with ``diag(theta I_n, Delta)``),
    rows and columns of the frequency channel of equal size (short intervals make one of them tiny)."""
    rows = float(np.linalg.norm(N[:n, n:]))
    cols = float(np.linalg.norm(N[n:, :n]))
    if rows > 0 and cols > 0:
        s = math.sqrt(cols / rows)
        N = N.copy()
        N[:n, :] *= s
        N[:, :n] /= s
    return N


class _IntervalTester:
    """mu upper bounds of the frequency-augmented matrix on intervals (warm-started)."""

    def __init__(self, sys: UncertainStateSpace, max_solves: int) -> None:
        self.sys = sys
        self.structure = BlockStructure((Block("real", sys.n, sys.n),)) + sys.structure
        self.max_solves = max(4, max_solves // 2)
        self.calls = 0

    def matrix(self, lo: float, hi: float, gamma: float) -> tuple[np.ndarray, str]:
        n = self.sys.n
        if math.isinf(hi):
            N = tail_matrix(self.sys, 0.0, 1.0 / lo)
            N[:n, :] *= gamma
            return _balance_theta(N, n), "tail"
        if math.isinf(lo):
            N = tail_matrix(self.sys, 1.0 / hi, 0.0)
            N[:n, :] *= gamma
            return _balance_theta(N, n), "tail-"
        N = interval_matrix(self.sys, lo, hi)
        N[:, :n] *= gamma
        return _balance_theta(N, n), "finite"

    def bound(self, lo: float, hi: float, gamma: float) -> float:
        """Certified mu of ``N`` with the frequency channel scaled by ``gamma``: ``< gamma`` proves
        ``mu(M(j w)) < gamma`` for every ``w`` in ``[lo, hi]`` (``hi = inf``: the tail)."""
        self.calls += 1
        N, _key = self.matrix(lo, hi, gamma)
        # cold start: a neighbouring interval's scalings can stall the iteration near a real-mu peak
        return _upper(N, self.structure, self.max_solves, goal=gamma)[0]

    def critical(self, lo: float, hi: float, gamma: float, seed: int) -> tuple[float, np.ndarray] | None:
        """A frequency in ``[lo, hi]`` (finite) and a ``Delta`` with ``det(I - M(j w) Delta) = 0`` (verified)."""
        if math.isinf(lo) or math.isinf(hi):
            return None
        N, _ = self.matrix(lo, hi, gamma)
        lb = mu_lower_bound(N, self.structure, seed=seed)
        if lb.delta is None or lb.value <= 0:
            return None
        n = self.sys.n
        theta = float(np.real(lb.delta[0, 0]))  # any theta: w is then outside [lo, hi], still valid
        w = 0.5 * (lo + hi) + 0.5 * (hi - lo) * gamma * theta
        D = np.array(lb.delta[n:, n:])
        s = self.sys.structure
        D = s.assemble([np.real(v) if b.kind == "real" else v for b, v in zip(s, s.split(D))])
        M = self.sys.frequency_matrix(w)
        smin = float(np.linalg.svd(np.eye(M.shape[0]) - M @ D, compute_uv=False)[-1])
        if smin > 1e-8:
            return None
        return w, D


def _initial_grid(sys: UncertainStateSpace, points: int, grid: Sequence[float] | None) -> np.ndarray:
    poles = np.linalg.eigvals(sys.A0)
    if grid is None:
        mags = np.abs(poles)
        lo = max(float(mags[mags > 0].min()) if np.any(mags > 0) else 1.0, 1e-12) * 0.1
        W = 4.0 * max(float(np.linalg.norm(sys.A0, 2)), float(mags.max(initial=0.0)), 1e-12)
        g = np.geomspace(lo, W, points)
        ims = np.abs(poles.imag)
        g = np.concatenate([[0.0], g, ims[(ims > lo) & (ims < W)]])
    else:
        g = np.asarray(grid, dtype=float)
        if g.ndim != 1 or g.size < 2 or not np.all(np.isfinite(g)) or g.min() < 0:
            raise InputError("grid: expected at least two finite frequencies >= 0 (rad/s)")
        g = np.concatenate([[0.0], g])
    g = np.unique(g)
    if not sys.is_real:
        g = np.unique(np.concatenate([-g, g]))
    return g


@dataclass
class _Cover:
    points: dict[float, float]  # w -> certified point upper bound of mu
    critical: list[tuple[float, np.ndarray]]  # (w, Delta) with det(I - M(j w) Delta) = 0
    intervals: list[tuple[float, float, float]]  # (lo, hi, gamma proved on it)
    gamma: float
    decided: bool  # target mode: every interval passed below the target
    tests: int


def _cover(sys: UncertainStateSpace, grid: np.ndarray, *, target: float | None, rtol: float, max_tests: int,
           max_solves: int, min_width: float = 1e-7, seed: int = 0) -> _Cover:
    """Intervals covering every frequency, each with a certified bound of mu.

    ``target`` None: the smallest common bound ``gamma`` (the largest point value times
    ``1 + rtol``, raised where an interval cannot be proved); ``target`` given: prove
    ``mu < target`` everywhere or stop as soon as a point or an interval fails for good.
    """
    warm = None
    points: dict[float, float] = {}
    lips: dict[float, list[_Lip]] = {}

    def point(w: float) -> float:
        nonlocal warm
        value, sc, lip = _point_mu(sys, w, warm, max_solves)
        if sc is not None and math.isfinite(w):
            warm = sc
        points[w] = value
        if lip:
            lips[w] = lip
        return value

    def lipschitz(lo: float, hi: float) -> float:
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo not in lips or hi not in lips:
            return math.inf
        h = 0.5 * (hi - lo)
        return max(min(x.bound(h) for x in lips[lo]), min(x.bound(h) for x in lips[hi]))

    for w in grid:
        point(float(w))
    point(math.inf)
    peak = max(points.values())
    if target is not None and peak >= target:
        return _Cover(points, [], [], target, False, 0)
    gamma = target if target is not None else max(peak * (1 + rtol), 1e-300)
    tester = _IntervalTester(sys, max_solves)
    g = sorted(points)[:-1]  # finite grid
    W_hi = g[-1]
    todo: list[tuple[float, float]] = [(g[i], g[i + 1]) for i in range(len(g) - 1)]
    todo.append((W_hi, math.inf))
    if not sys.is_real:
        todo.append((-math.inf, g[0]))
    done: list[tuple[float, float, float]] = []
    crit: list[tuple[float, np.ndarray]] = []
    while todo:
        lo, hi = todo.pop()
        if lipschitz(lo, hi) < gamma:  # cheap: no LMI on this interval
            done.append((lo, hi, gamma))
            continue
        b = tester.bound(lo, hi, gamma)
        if b < gamma:
            done.append((lo, hi, gamma))
            continue
        # a destabilising frequency inside? (mu of M is discontinuous for real blocks: the grid
        # can miss the peak; the augmented lower bound finds the frequency itself)
        hit = tester.critical(lo, hi, gamma, seed)
        if hit is not None:
            crit.append(hit)
            mu_w = 1.0 / float(np.abs(hit[1]).max())
            if target is not None and mu_w >= target:
                return _Cover(points, crit, done, gamma, False, tester.calls)
            if target is None and mu_w * (1 + rtol) > gamma:
                gamma = mu_w * (1 + rtol)
                todo.append((lo, hi))
                continue
        if tester.calls >= max_tests:
            if target is not None:
                return _Cover(points, crit, done, gamma, False, tester.calls)
            gamma *= 1 + 10 * rtol  # budget spent: raise the level until the interval is proved
            todo.append((lo, hi))
            if gamma > 1e12 * max(peak, 1e-300):
                raise InputError("frequency certificate: cannot bound mu on an interval (ill-posed system?)")
            continue
        if math.isinf(hi):  # tail: push it out
            todo.append((lo, 2.0 * lo))
            todo.append((2.0 * lo, math.inf))
            v = point(2.0 * lo)
        elif math.isinf(lo):
            todo.append((2.0 * hi, hi))
            todo.append((-math.inf, 2.0 * hi))
            v = point(2.0 * hi)
        elif hi - lo <= min_width * max(abs(lo), abs(hi), 1.0):
            if target is not None:
                return _Cover(points, crit, done, gamma, False, tester.calls)
            gamma *= 1 + 10 * rtol
            todo.append((lo, hi))
            continue
        else:
            mid = 0.5 * (lo + hi)
            todo.append((lo, mid))
            todo.append((mid, hi))
            v = point(mid)
        if target is not None and v >= target:
            return _Cover(points, crit, done, gamma, False, tester.calls)
        if target is None and v * (1 + rtol) > gamma:
            gamma = v * (1 + rtol)  # passed intervals stay proved at a larger level (monotone)
    done.sort()
    return _Cover(points, crit, done, gamma, True, tester.calls)


@dataclass(frozen=True)
class RobustStability:
    """Certified robust stability margin of an uncertain LTI system.

    Attributes
    ----------
    margin : float
        Certified lower bound of the margin: every plant with ``|delta_i| <= k`` (normalised
        parameters, the box scaled by ``k``) is stable for all ``k < margin`` (``inf`` only
        when the certified bound of mu is 0 at every frequency).
    margin_upper : float
        Upper bound of the margin: a plant with ``|delta_i| <= margin_upper`` has a pole on the
        imaginary axis (``inf`` if none was found).
    worst_frequency : float
        Frequency of that pole (rad/s, nan if none).
    worst_parameters : dict
        Physical values of the destabilising plant.
    worst_delta : list
        Its normalised parameters (one per block).
    boundary_pole : complex
        The pole of that plant nearest the imaginary axis.
    frequencies, mu_upper : ndarray
        Grid points (rad/s, ``inf`` last) and the certified upper bound of mu at each.
    mu_lower_frequencies, mu_lower : ndarray
        Points where the lower bound was evaluated and its value there.
    intervals : list of (lo, hi, bound)
        The frequency intervals and the certified bound of mu on each (the last one is the
        tail ``[W, inf]``).
    peak_bound : float
        ``max`` of the interval bounds (``1 / margin``).
    nominal_abscissa : float
        ``max Re`` of the nominal poles (< 0).
    points, wall_time, cpu_time : int, float, float
        mu evaluations and the time taken (s).
    """

    margin: float
    margin_upper: float
    worst_frequency: float
    worst_parameters: dict[str, Any]
    worst_delta: list[Any]
    boundary_pole: complex
    frequencies: np.ndarray
    mu_upper: np.ndarray
    mu_lower_frequencies: np.ndarray
    mu_lower: np.ndarray
    intervals: list[tuple[float, float, float]]
    peak_bound: float
    nominal_abscissa: float
    structure: str
    parameter_names: list[str]
    points: int
    wall_time: float
    cpu_time: float
    converged: bool

    def to_dict(self) -> dict[str, Any]:
        from robustgain.files import to_jsonable

        return to_jsonable({
            "margin": self.margin, "margin_upper": self.margin_upper,
            "worst_frequency": self.worst_frequency, "worst_parameters": self.worst_parameters,
            "worst_delta": self.worst_delta, "boundary_pole": self.boundary_pole,
            "frequencies": self.frequencies, "mu_upper": self.mu_upper,
            "mu_lower_frequencies": self.mu_lower_frequencies, "mu_lower": self.mu_lower,
            "intervals": [list(iv) for iv in self.intervals], "peak_bound": self.peak_bound,
            "nominal_abscissa": self.nominal_abscissa, "structure": self.structure,
            "parameters": self.parameter_names, "points": self.points,
            "wall_time": self.wall_time, "cpu_time": self.cpu_time, "converged": self.converged})


def _check_nominal(sys: UncertainStateSpace, what: str = "system") -> float:
    poles = np.linalg.eigvals(sys.A0)
    ab = float(poles.real.max())
    if not ab < 0:
        raise InputError(f"{what}: unstable at the centre of the box (max Re pole {ab:.6g} 1/s >= 0); "
                         "robust stability needs a stable nominal system")
    return ab


def _abscissa(sys: UncertainStateSpace, delta: np.ndarray) -> tuple[float, complex]:
    """``max Re eig A(delta)`` and that pole (``inf`` if the LFT is singular: a pole at infinity)."""
    try:
        lam = np.linalg.eigvals(sys.matrix(delta))
    except np.linalg.LinAlgError:
        return math.inf, complex(math.inf, 0.0)
    if not np.all(np.isfinite(lam)):
        return math.inf, complex(math.inf, 0.0)
    i = int(np.argmax(lam.real))
    return float(lam[i].real), complex(lam[i])


def _first_crossing(sys: UncertainStateSpace, direction: np.ndarray, t_max: float, steps: int = 64
                    ) -> tuple[float, complex] | None:
    """Smallest ``t`` in ``(0, t_max]`` with ``max Re eig A(t direction) = 0`` (bisection), or None."""
    prev = 0.0
    for t in np.linspace(0.0, t_max, steps + 1)[1:]:
        if _abscissa(sys, t * direction)[0] >= 0:
            lo, hi = prev, float(t)
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if _abscissa(sys, mid * direction)[0] >= 0:
                    hi = mid
                else:
                    lo = mid
                if hi - lo <= 1e-15 * hi:
                    break
            return hi, _abscissa(sys, hi * direction)[1]
        prev = float(t)
    return None


def _destabilising(sys: UncertainStateSpace, points: Mapping[float, float], k_cert: float, seed: int,
                   lower_points: int, critical: Sequence[tuple[float, np.ndarray]] = ()
                   ) -> tuple[float, np.ndarray | None, complex, list[tuple[float, float]]]:
    """The smallest destabilising ``Delta`` found (mu lower bound, then rays); and lower-bound samples."""
    s = sys.structure
    finite = [(w, b) for w, b in points.items() if math.isfinite(w)]
    top = sorted(finite, key=lambda p: -p[1])[:max(1, lower_points)]
    lowers: list[tuple[float, float]] = []
    best_t, best_dir, best_lam = math.inf, None, complex("nan")
    found: list[np.ndarray] = [np.asarray(D) for _, D in critical]
    lowers.extend((float(w), 1.0 / float(np.abs(D).max())) for w, D in critical)
    for w, _ in top:
        lb = mu_lower_bound(sys.frequency_matrix(w), s, seed=seed)
        lowers.append((w, float(lb.value)))
        if lb.delta is not None and lb.value > 0:
            found.append(np.asarray(lb.delta))
    for D in found:
        vals = s.split(D)
        d = s.assemble([np.real(v) if b.kind == "real" else v for b, v in zip(s, vals)])
        t0 = float(np.abs(np.array([complex(v) for v in s.split(d)])).max())
        if t0 <= 0:
            continue
        unit = d / t0
        hit = _first_crossing(sys, unit, t0 * (1 + 1e-9))
        if hit and hit[0] < best_t:
            best_t, best_dir, best_lam = hit[0], unit, hit[1]
    # rays through vertices (real blocks) / random extreme points: finds crossings mu_lower misses
    rng = np.random.default_rng(seed)
    nb = len(s)
    cands = []
    if all(b.kind == "real" for b in s) and nb <= 6:
        import itertools

        cands = [np.array(v, float) for v in itertools.product((-1.0, 1.0), repeat=nb)]
    for _ in range(64):
        vals = []
        for b in s:
            if b.kind == "real":
                vals.append(rng.choice([-1.0, 1.0]) if rng.uniform() < 0.5 else rng.uniform(-1, 1))
            else:
                vals.append(np.exp(2j * np.pi * rng.uniform()))
        v = np.array(vals, complex)
        v = v / np.abs(v).max()
        cands.append(v)
    t_lim = min(best_t, (8.0 / k_cert if k_cert > 0 and math.isfinite(1.0 / k_cert) else 8.0) * 1.0)
    t_lim = max(t_lim, k_cert * 1.0001) if math.isfinite(k_cert) else t_lim
    if not math.isfinite(t_lim):
        t_lim = 1e3
    for v in cands:
        unit = s.assemble(list(v))
        hit = _first_crossing(sys, unit, t_lim, steps=24)
        if hit and hit[0] < best_t:
            best_t, best_dir, best_lam = hit[0], unit, hit[1]
            t_lim = best_t
    if best_dir is None:
        return math.inf, None, complex("nan"), lowers
    return best_t, best_t * best_dir, best_lam, lowers


def robust_stability(sys: UncertainStateSpace, *, grid: Sequence[float] | None = None, points: int = 30,
                     rtol: float = 0.01, max_tests: int = 400, max_solves: int = 20, seed: int = 0,
                     lower_points: int = 5, destabilise: bool = True) -> RobustStability:
    """Certified robust stability margin of ``sys`` over every frequency.

    Parameters
    ----------
    sys : UncertainStateSpace
    grid : sequence of float, optional
        Initial frequency grid (rad/s, >= 0; 0 is added); default: a log grid of ``points``
        points plus the nominal poles' frequencies. Beyond it the tail up to infinity is
        certified too.
    rtol : float
        The common interval bound starts at the largest point bound times ``1 + rtol``;
        intervals that do not prove it are halved.
    max_tests : int
        Budget of interval tests; once spent, the level is raised until the rest is proved
        (``converged`` False).
    max_solves : int
        Convex solves per mu upper bound.
    seed : int
        Seed of the lower-bound search.
    lower_points : int
        Frequencies (of the largest point upper bounds) where the mu lower bound is computed.
    destabilise : bool
        Search the destabilising plant (``margin_upper``); False skips it.

    Returns
    -------
    RobustStability

    Raises
    ------
    InputError
        If the nominal (centre) system is not stable.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    ab = _check_nominal(sys)
    g = _initial_grid(sys, points, grid)
    cov = _cover(sys, g, target=None, rtol=rtol, max_tests=max_tests, max_solves=max_solves, seed=seed)
    peak = cov.gamma
    margin = 1.0 / peak if peak > 0 else math.inf
    if destabilise:
        t_up, dstar, lam, lowers = _destabilising(sys, cov.points, margin, seed, lower_points, cov.critical)
    else:
        t_up, dstar, lam, lowers = math.inf, None, complex("nan"), []
    lowers.sort()
    worst_params = sys.values_of(dstar) if dstar is not None else {}
    worst_delta = [complex(v) if b.kind != "real" else float(np.real(v))
                   for b, v in zip(sys.structure, sys.structure.split(dstar))] if dstar is not None else []
    ws = sorted(cov.points)
    return RobustStability(
        margin=float(margin), margin_upper=float(t_up),
        worst_frequency=float(abs(lam.imag)) if dstar is not None else float("nan"),
        worst_parameters=worst_params, worst_delta=worst_delta, boundary_pole=lam,
        frequencies=np.array(ws), mu_upper=np.array([cov.points[w] for w in ws]),
        mu_lower_frequencies=np.array([w for w, _ in lowers]), mu_lower=np.array([v for _, v in lowers]),
        intervals=cov.intervals, peak_bound=float(peak), nominal_abscissa=ab, structure=str(sys.structure),
        parameter_names=sys.names, points=len(ws) + cov.tests, wall_time=time.perf_counter() - t0,
        cpu_time=time.process_time() - c0, converged=cov.decided and cov.tests < max_tests)


def certifies(sys: UncertainStateSpace, *, k: float = 1.0, grid: Sequence[float] | None = None, points: int = 20,
              max_tests: int = 300, max_solves: int = 15) -> bool:
    """True if every plant with ``|delta_i| <= k`` is certified stable at every frequency."""
    try:
        _check_nominal(sys)
    except InputError:
        return False
    scaled = UncertainStateSpace(sys.A0, sys.Bd * k, sys.Cd, sys.Ddd * k, sys.structure, sys.parameters)
    cov = _cover(scaled, _initial_grid(scaled, points, grid), target=1.0, rtol=0.0, max_tests=max_tests,
                 max_solves=max_solves)
    return cov.decided


# ============================================================================ sampling
@dataclass(frozen=True)
class SampledCheck:
    """Sampled plants in the box scaled by ``scale``: their worst decay rate.

    Attributes
    ----------
    n, seed, scale : int, int, float
    worst_decay_rate : float
        ``min over samples of -max Re eig`` (1/s).
    unstable : int
        Samples with a pole in the closed right half plane.
    worst_parameters : dict
        The sample with the slowest decay.
    """

    n: int
    seed: int
    scale: float
    worst_decay_rate: float
    unstable: int
    worst_parameters: dict[str, Any]
    wall_time: float

    def to_dict(self) -> dict[str, Any]:
        from robustgain.files import to_jsonable

        return to_jsonable({"n": self.n, "seed": self.seed, "scale": self.scale,
                            "worst_decay_rate": self.worst_decay_rate, "unstable": self.unstable,
                            "worst_parameters": self.worst_parameters, "wall_time": self.wall_time})


def sample_check(sys: UncertainStateSpace, n: int = 10000, *, seed: int = 0, scale: float = 1.0,
                 vertices: bool = True, batch: int = 2000) -> SampledCheck:
    """Sample ``n`` plants uniformly in the box scaled by ``scale`` (plus its vertices, if few)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"samples: expected an integer >= 1, got {n!r}")
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    s = sys.structure
    deltas = [s.random_deltas(rng, n, radius=scale)]
    if vertices and all(b.kind == "real" for b in s) and len(s) <= 10:
        import itertools

        vs = [s.assemble([scale * x for x in v]) for v in itertools.product((-1.0, 1.0), repeat=len(s))]
        deltas.append(np.array(vs))
    D = np.concatenate(deltas)
    worst, worst_i, unstable = math.inf, 0, 0
    for start in range(0, len(D), batch):
        A = sys.matrix(D[start:start + batch])
        mr = np.linalg.eigvals(A).real.max(axis=-1)
        unstable += int((mr >= 0).sum())
        i = int(np.argmax(mr))
        if -mr[i] < worst:
            worst, worst_i = float(-mr[i]), start + i
    return SampledCheck(len(D), seed, float(scale), worst, unstable, sys.values_of(D[worst_i]),
                        time.perf_counter() - t0)


# ============================================================================ decay rate
@dataclass(frozen=True)
class DecayRate:
    """Certified worst-case decay rate over the box.

    Attributes
    ----------
    rate : float
        Certified: every plant of the box has all poles left of ``-rate`` (1/s).
    rate_upper : float
        Smallest failed bisection point (the certificate could not be given there).
    sampled : SampledCheck or None
        Sampled worst decay rate (an upper bound of the true one).
    tests : list of (sigma, certified)
        The bisection history.
    wall_time, cpu_time : float
    """

    rate: float
    rate_upper: float
    sampled: SampledCheck | None
    tests: list[tuple[float, bool]]
    wall_time: float
    cpu_time: float

    def to_dict(self) -> dict[str, Any]:
        from robustgain.files import to_jsonable

        return to_jsonable({"rate": self.rate, "rate_upper": self.rate_upper,
                            "sampled": None if self.sampled is None else self.sampled.to_dict(),
                            "tests": [list(t) for t in self.tests], "wall_time": self.wall_time,
                            "cpu_time": self.cpu_time})


def decay_rate(sys: UncertainStateSpace, *, samples: int = 2000, seed: int = 0, rtol: float = 2e-3,
               max_tests: int = 14, points: int = 20, max_tests_each: int = 300, max_solves: int = 15,
               ) -> DecayRate:
    """Certified worst-case decay rate: the largest ``sigma`` with ``A(Delta) + sigma I`` robustly stable.

    Bisection on ``sigma`` between a certified value and the sampled worst decay rate (an
    upper bound of the true one); each test is the interval certificate at ``k = 1``.
    Stops when the bracket is below ``rtol`` times the nominal decay rate.

    Raises
    ------
    InputError
        If the nominal system is not stable.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    nominal = -_check_nominal(sys)
    sampled = sample_check(sys, samples, seed=seed) if samples else None
    hi = min(nominal, sampled.worst_decay_rate) if sampled else nominal
    tests: list[tuple[float, bool]] = []

    def test(sigma: float) -> bool:
        ok = certifies(sys.shifted(sigma), points=points, max_tests=max_tests_each, max_solves=max_solves)
        tests.append((float(sigma), ok))
        return ok

    scale = max(abs(nominal), 1e-12)
    # a certified lower end: step down from the sampled worst until certified
    lo = hi - 0.05 * scale
    step = 0.05 * scale
    while not test(lo):
        hi = lo
        step *= 4.0
        lo = lo - step
        if len(tests) > max_tests:
            return DecayRate(-math.inf, hi, sampled, tests, time.perf_counter() - t0, time.process_time() - c0)
    # does the sampled value itself certify (to the tolerance)?
    cand = hi - rtol * scale
    if cand > lo and test(cand):
        lo = cand
    else:
        hi = min(hi, cand) if cand > lo else hi
        while hi - lo > rtol * scale and len(tests) < max_tests:
            mid = 0.5 * (lo + hi)
            if test(mid):
                lo = mid
            else:
                hi = mid
    return DecayRate(float(lo), float(hi), sampled, tests, time.perf_counter() - t0, time.process_time() - c0)
