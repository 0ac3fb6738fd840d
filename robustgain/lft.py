"""Linear fractional transformations and the builders of uncertain influence coefficients.

Convention (seed 002): ``T = F_u(G, Delta) = G22 + G21 Delta (I - G11 Delta)^-1 G12``,
``Delta = diag(blocks)`` with ``|delta_i| <= 1`` after normalisation.

Builders (each exact; tests compare with direct evaluation):

* :func:`dynamic_stiffness_lft` -- ``T = C_out Z(theta)^-1 B``, parameters affine in ``Z``;
* :func:`state_space_lft` -- ``T = C (j Omega I - A)^-1 B + D`` with affine ``A, B, C, D``;
* :func:`influence_lft` -- measured ``T_hat`` with complex error discs or a full-block error;
* :func:`speed_band_lft` -- the speed itself as a real parameter over a band.

Examples
--------
>>> from robustgain.plants import two_mass_example
>>> model = two_mass_example()
>>> g = dynamic_stiffness_lft(model, omega=1.2)
>>> str(g.structure)
'r1'
>>> import numpy as np
>>> bool(np.allclose(g.at({"k1": 0.5}), model.influence(1.2, {"k1": 0.5}), atol=1e-12))
True
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robustgain.errors import IllPosedLFTError, InputError, ParameterError, StructureError
from robustgain.plants.structural import StructuralModel
from robustgain.uncertainty import Block, BlockStructure, ComplexParameter, RealParameter

__all__ = [
    "BandPencil",
    "UncertainLFT",
    "band_pencil",
    "dynamic_stiffness_lft",
    "influence_lft",
    "lower_lft",
    "speed_band_lft",
    "star_product",
    "state_space_lft",
    "upper_lft",
]


# ----------------------------------------------------------------------------- primitives
def upper_lft(G11, G12, G21, G22, delta: np.ndarray) -> np.ndarray:
    """``F_u = G22 + G21 Delta (I - G11 Delta)^-1 G12``; ``delta`` may be a stack ``(..., P, Q)``.

    Raises
    ------
    IllPosedLFTError
        If ``I - G11 Delta`` is singular.
    """
    delta = np.asarray(delta, dtype=complex)
    q = G11.shape[0]
    Imat = np.eye(q)
    K = Imat - G11 @ delta
    try:
        X = np.linalg.solve(K, np.broadcast_to(G12, K.shape[:-2] + G12.shape))
    except np.linalg.LinAlgError:
        raise IllPosedLFTError("LFT is ill-posed: I - G11 Delta is singular") from None
    return G22 + G21 @ delta @ X


def lower_lft(P: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``F_l(P, K) = P11 + P12 K (I - P22 K)^-1 P21``; the partition follows ``K`` (``nu x ny``)."""
    nu, ny = K.shape
    P11, P12 = P[:-ny, :-nu], P[:-ny, -nu:]
    P21, P22 = P[-ny:, :-nu], P[-ny:, -nu:]
    return P11 + P12 @ K @ np.linalg.solve(np.eye(ny) - P22 @ K, P21)


def star_product(P: np.ndarray, Q: np.ndarray, ny: int, nu: int) -> np.ndarray:
    """Redheffer star product ``S(P, Q)``: P's lower channel closed with Q's upper channel.

    ``P22`` is the last ``ny`` rows and ``nu`` columns of ``P``; ``Q11`` is the first
    ``nu`` rows and ``ny`` columns of ``Q`` (DESIGN.md section 2 formulas).

    >>> P = np.arange(9.0).reshape(3, 3) / 10; Q = np.eye(2) / 3
    >>> S = star_product(P, Q, ny=1, nu=1)
    >>> S.shape
    (3, 3)
    """
    P = np.asarray(P, dtype=complex)
    Q = np.asarray(Q, dtype=complex)
    P11, P12 = P[:-ny, :-nu], P[:-ny, -nu:]
    P21, P22 = P[-ny:, :-nu], P[-ny:, -nu:]
    Q11, Q12 = Q[:nu, :ny], Q[:nu, ny:]
    Q21, Q22 = Q[nu:, :ny], Q[nu:, ny:]
    Ey = np.linalg.inv(np.eye(ny) - P22 @ Q11)
    Eu = np.linalg.inv(np.eye(nu) - Q11 @ P22)
    S11 = P11 + P12 @ Q11 @ Ey @ P21
    S12 = P12 @ Eu @ Q12
    S21 = Q21 @ Ey @ P21
    S22 = Q22 + Q21 @ P22 @ Eu @ Q12
    return np.block([[S11, S12], [S21, S22]])


# ----------------------------------------------------------------------------- the object
@dataclass(frozen=True)
class UncertainLFT:
    """An uncertain matrix ``T = F_u(G, Delta)`` with its block structure.

    Attributes
    ----------
    G11, G12, G21, G22 : ndarray
        Partition; ``G22`` is ``T`` at ``Delta = 0`` (the centre of the box).
    structure : BlockStructure
        Structure of ``Delta`` (normalised: every block in the unit ball).
    parameters : tuple
        One entry per block: the physical parameter (``RealParameter`` or
        ``ComplexParameter``) behind a scalar block, or ``None`` (full blocks,
        unnamed discs).
    nominal_delta : tuple of float
        Normalised value of each block at the nominal parameters (``T_hat`` is
        ``F_u`` there; 0 when the nominal is the centre).
    """

    G11: np.ndarray
    G12: np.ndarray
    G21: np.ndarray
    G22: np.ndarray
    structure: BlockStructure
    parameters: tuple[Any, ...] = ()
    nominal_delta: tuple[complex, ...] = ()
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        G11 = np.asarray(self.G11, dtype=complex)
        q, p = self.structure.matrix_shape
        if G11.shape != (q, p):
            raise StructureError(f"G11: shape {G11.shape} does not fit blocks '{self.structure}'")
        G22 = np.atleast_2d(np.asarray(self.G22, dtype=complex))
        G12 = np.asarray(self.G12, dtype=complex).reshape(q, G22.shape[1])
        G21 = np.asarray(self.G21, dtype=complex).reshape(G22.shape[0], p)
        for name, val in (("G11", G11), ("G12", G12), ("G21", G21), ("G22", G22)):
            if not np.all(np.isfinite(val)):
                raise InputError(f"{name}: contains NaN or infinite entries")
            object.__setattr__(self, name, val)
        params = tuple(self.parameters) or (None,) * len(self.structure)
        if len(params) != len(self.structure):
            raise StructureError("parameters: need one entry per block")
        object.__setattr__(self, "parameters", params)
        nd = tuple(self.nominal_delta) or (0.0,) * len(self.structure)
        object.__setattr__(self, "nominal_delta", nd)

    # -------------------------------------------------------------- views
    @property
    def shape(self) -> tuple[int, int]:
        """Shape ``(n, m)`` of ``T``."""
        return self.G22.shape

    @property
    def matrix(self) -> np.ndarray:
        """The whole interconnection ``[[G11, G12], [G21, G22]]``."""
        return np.block([[self.G11, self.G12], [self.G21, self.G22]])

    @property
    def parameter_names(self) -> list[str]:
        return [p.name for p in self.parameters if p is not None]

    # -------------------------------------------------------------- evaluation
    def upper(self, delta: np.ndarray) -> np.ndarray:
        """``F_u(G, Delta)``; ``delta`` is a structured ``P x Q`` matrix or a stack of them."""
        return upper_lft(self.G11, self.G12, self.G21, self.G22, delta)

    def delta_of(self, values: Mapping[str, complex]) -> np.ndarray:
        """Structured ``Delta`` for physical parameter values (unnamed blocks at their nominal)."""
        known = {p.name for p in self.parameters if p is not None}
        for k in values:
            if k not in known:
                raise ParameterError(f"unknown parameter {k!r}; this LFT has {sorted(known)}")
        blocks = []
        for p, b, d0 in zip(self.parameters, self.structure, self.nominal_delta):
            if p is None or p.name not in values:
                blocks.append(d0 if b.is_scalar else np.zeros((b.rows, b.cols)))
            elif isinstance(p, RealParameter):
                blocks.append(p.normalise(float(np.real(values[p.name]))))
            else:
                blocks.append((complex(values[p.name]) - p.nominal) / p.radius if p.radius else 0.0)
        return self.structure.assemble(blocks)

    def at(self, values: Mapping[str, complex] | None = None) -> np.ndarray:
        """``T`` at physical parameter values (nominal for those not given)."""
        return self.upper(self.delta_of(values or {}))

    @property
    def nominal(self) -> np.ndarray:
        """``T_hat``: ``T`` at the nominal parameters."""
        return self.at({})

    def sample_deltas(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` random structured ``Delta`` (uniform on real ranges and discs), shape ``(n, P, Q)``."""
        return self.structure.random_deltas(rng, n)

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` plant instances: ``(deltas, T)`` with ``T`` of shape ``(n, n_out, n_in)``."""
        deltas = self.sample_deltas(rng, n)
        return deltas, self.upper(deltas)

    def parameter_values(self, deltas: np.ndarray) -> dict[str, np.ndarray]:
        """Physical values of the named parameters for a stack of ``Delta``."""
        out = {}
        for p, rs, cs in zip(self.parameters, self.structure.row_slices(), self.structure.col_slices()):
            if p is None:
                continue
            d = deltas[..., rs.start, cs.start]
            out[p.name] = (p.center + p.radius * d.real) if isinstance(p, RealParameter) else (
                p.nominal + p.radius * d)
        return out

    def select_inputs(self, cols: slice | Sequence[int]) -> UncertainLFT:
        """The LFT of some columns of ``T`` (same uncertainty)."""
        return UncertainLFT(self.G11, self.G12[:, cols], self.G21, self.G22[:, cols], self.structure,
                            self.parameters, self.nominal_delta)

    def well_posedness(self):
        """Certified mu bounds of ``G11``: well-posed on the whole box iff ``mu(G11) < 1``."""
        from robustgain.mu import mu_bounds

        if "wp" not in self._cache:
            self._cache["wp"] = mu_bounds(self.G11, self.structure)
        return self._cache["wp"]

    def check_well_posed(self, what: str = "uncertainty box") -> None:
        """Raise :class:`IllPosedLFTError` unless ``mu(G11) < 1`` is certified."""
        b = self.well_posedness()
        if b.upper.value < 1.0:
            return
        names = ", ".join(self.parameter_names) or "the uncertain blocks"
        if b.lower.value >= 1.0:
            worst = self.parameter_values(b.lower.delta[None])  # Delta* itself is singular
            at = ", ".join(f"{k} = {float(np.real(v[0])):.6g}" for k, v in worst.items())
            raise IllPosedLFTError(
                f"{what}: the model is singular inside the box of {names}"
                + (f" (at {at})" if at else "") + "; shrink the ranges")
        raise IllPosedLFTError(
            f"{what}: cannot certify that the model stays regular on the box of {names} "
            f"(mu(G11) in [{b.lower.value:.4g}, {b.upper.value:.4g}]); shrink the ranges")

    def to_dict(self) -> dict[str, Any]:
        return {
            "structure": str(self.structure),
            "parameters": [None if p is None else p.to_dict() for p in self.parameters],
            "G": self.matrix,
            "shape": list(self.shape),
        }


# ----------------------------------------------------------------------------- builders
def _factor(H: np.ndarray, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """Rank factorisation ``H = L R`` by SVD (numerical rank, relative tolerance)."""
    U, s, Vh = np.linalg.svd(H)
    if s.size == 0 or s[0] == 0:
        return np.zeros((H.shape[0], 0)), np.zeros((0, H.shape[1]))
    r = int(np.sum(s > rtol * s[0]))
    root = np.sqrt(s[:r])
    return U[:, :r] * root, root[:, None] * Vh[:r]


@dataclass(frozen=True)
class _AffineTerm:
    """``theta`` perturbs the generalised system ``N x = B u, y = C x + D u`` affinely."""

    parameter: RealParameter
    dN: np.ndarray
    dB: np.ndarray | None = None
    dC: np.ndarray | None = None
    dD: np.ndarray | None = None


@dataclass(frozen=True)
class _FactoredTerms:
    """Rank factors of affine parameter terms: ``theta_i`` enters as ``delta_i I_{r_i}``.

    The interconnection of ``N x = B u + LA w, z = RX x + RU u, y = C x + D u + LC w`` is
    ``[[RX N^-1 LA, RX N^-1 B + RU], [C N^-1 LA + LC, C N^-1 B + D]]``.
    """

    LA: np.ndarray
    LC: np.ndarray
    RX: np.ndarray
    RU: np.ndarray
    blocks: tuple[Block, ...]
    parameters: tuple[RealParameter, ...]
    nominal: tuple[float, ...]


def _factor_terms(n: int, m: int, p: int, terms: Sequence[_AffineTerm], what: str,
                  allow_none: bool = False) -> _FactoredTerms:
    """Factor each uncertain term's ``[[-dN, dB], [dC, dD]] * radius`` (parameters without width skipped).

    Raises :class:`ParameterError` when no parameter is uncertain, unless ``allow_none``.
    """
    LA, LC, RX, RU, blocks, params, nominal = [], [], [], [], [], [], []
    for t in terms:
        par = t.parameter
        if not par.is_uncertain:
            continue
        H = np.block([
            [-np.asarray(t.dN, complex), np.zeros((n, m)) if t.dB is None else np.asarray(t.dB, complex)],
            [np.zeros((p, n)) if t.dC is None else np.asarray(t.dC, complex),
             np.zeros((p, m)) if t.dD is None else np.asarray(t.dD, complex)],
        ]) * par.radius
        L, R = _factor(H)
        if L.shape[1] == 0:
            raise ParameterError(f"{par.name}: has no effect on the model (zero direction)")
        LA.append(L[:n])
        LC.append(L[n:])
        RX.append(R[:, :n])
        RU.append(R[:, n:])
        blocks.append(Block("real", L.shape[1], L.shape[1]))
        params.append(par)
        nominal.append(par.normalise(par.nominal))
    if not blocks:
        if not allow_none:
            raise ParameterError(f"{what}: no uncertain parameter (every range has zero width)")
        return _FactoredTerms(np.zeros((n, 0), complex), np.zeros((p, 0), complex), np.zeros((0, n), complex),
                              np.zeros((0, m), complex), (), (), ())
    return _FactoredTerms(np.hstack(LA), np.hstack(LC), np.vstack(RX), np.vstack(RU), tuple(blocks),
                          tuple(params), tuple(nominal))


def _resolvent_lft(
    N0: np.ndarray, B0: np.ndarray, C0: np.ndarray, D0: np.ndarray | None,
    terms: Sequence[_AffineTerm], *, check: bool = True, what: str = "model",
) -> UncertainLFT:
    """``T = C N^-1 B + D`` with ``N, B, C, D`` affine in real parameters, as an exact LFT.

    ``N0``, ``B0``, ``C0``, ``D0`` are evaluated at the parameter centres; each term's
    matrices are per unit of its parameter and are scaled by the radius here.
    """
    n = N0.shape[0]
    m, p = B0.shape[1], C0.shape[0]
    D0 = np.zeros((p, m), complex) if D0 is None else np.asarray(D0, complex)
    try:
        Phi = np.linalg.inv(N0)
    except np.linalg.LinAlgError:
        raise IllPosedLFTError(f"{what}: singular at the centre of the box "
                               "(undamped resonance at the operating speed?)") from None
    if np.linalg.cond(N0) > 1e14:
        raise IllPosedLFTError(f"{what}: numerically singular at the centre of the box "
                               "(undamped resonance at the operating speed?)")
    f = _factor_terms(n, m, p, terms, what)
    G11 = f.RX @ Phi @ f.LA
    G12 = f.RX @ Phi @ B0 + f.RU
    G21 = C0 @ Phi @ f.LA + f.LC
    G22 = C0 @ Phi @ B0 + D0
    g = UncertainLFT(G11, G12, G21, G22, BlockStructure(f.blocks), f.parameters, f.nominal)
    if check:
        g.check_well_posed(what)
    return g


_FACTOR = {"mass": lambda w: -(w**2), "damping": lambda w: 1j * w, "stiffness": lambda w: 1.0}


def dynamic_stiffness_lft(model: StructuralModel, omega: float, *, check: bool = True) -> UncertainLFT:
    """Influence coefficients ``T = C_out Z(theta)^-1 B`` of a structural model as an exact LFT.

    ``Z = -Omega^2 M + j Omega (C + Omega G) + K`` with every uncertain parameter
    affine in ``M``, ``C`` or ``K``; each parameter becomes a repeated real scalar
    block whose size is the rank of its direction matrix.

    Parameters
    ----------
    model : StructuralModel
    omega : float
        Operating speed, rad/s.
    check : bool
        Certify well-posedness on the whole box (``mu(G11) < 1``).

    Raises
    ------
    IllPosedLFTError
        ``Z`` singular at the centre or somewhere on the box.
    """
    omega = float(omega)
    centres = {t.parameter.name: t.parameter.center for t in model.parameters}
    Z0 = model.dynamic_stiffness(omega, centres)
    terms = [_AffineTerm(t.parameter, _FACTOR[t.matrix](omega) * t.direction) for t in model.parameters]
    return _resolvent_lft(Z0, model.inputs.astype(complex), model.outputs.astype(complex), None, terms,
                          check=check, what=f"plant at {omega:g} rad/s")


def _as_abcd(nominal: Any) -> tuple[np.ndarray, ...]:
    try:
        import control

        if isinstance(nominal, control.StateSpace):
            return tuple(np.asarray(x, dtype=float) for x in (nominal.A, nominal.B, nominal.C, nominal.D))
    except ImportError:  # pragma: no cover
        pass
    if len(nominal) != 4:
        raise InputError("state space: expected a control.StateSpace or a tuple (A, B, C, D)")
    return tuple(np.atleast_2d(np.asarray(x, dtype=float)) for x in nominal)


def state_space_lft(
    nominal: Any,
    terms: Sequence[tuple[RealParameter, Mapping[str, np.ndarray]]],
    omega: float,
    *,
    check: bool = True,
) -> UncertainLFT:
    """``T = C (j Omega I - A)^-1 B + D`` with ``A, B, C, D`` affine in real parameters.

    Parameters
    ----------
    nominal : control.StateSpace or tuple (A, B, C, D)
        The model at the parameters' *nominal* values.
    terms : sequence of (RealParameter, dict)
        For each parameter, ``{"A": dA, "B": dB, "C": dC, "D": dD}`` (any subset):
        the change of each matrix per unit change of the parameter.
    omega : float
        Operating speed, rad/s.

    Examples
    --------
    >>> import control
    >>> a = RealParameter.percent("a", 2.0, 20)
    >>> sys0 = control.ss([[-2.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> g = state_space_lft(sys0, [(a, {"A": [[-1.0]]})], omega=1.0)
    >>> bool(np.isclose(g.at({"a": 2.3})[0, 0], 1 / (1j + 2.3)))
    True
    """
    A, B, C, D = _as_abcd(nominal)
    n = A.shape[0]
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
        raise InputError(f"state space: inconsistent shapes A{A.shape} B{B.shape} C{C.shape} D{D.shape}")
    shift = {"A": A.copy(), "B": B.copy(), "C": C.copy(), "D": D.copy()}
    aff = []
    for par, mats in terms:
        unknown = set(mats) - set("ABCD")
        if unknown:
            raise InputError(f"{par.name}: unknown matrix {sorted(unknown)[0]!r}; expected A, B, C or D")
        d = {k: np.atleast_2d(np.asarray(v, dtype=complex)) for k, v in mats.items()}
        for k, v in d.items():
            if v.shape != shift[k].shape:
                raise InputError(f"{par.name}.{k}: expected shape {shift[k].shape}, got {v.shape}")
            shift[k] = shift[k] + (par.center - par.nominal) * v
        aff.append(_AffineTerm(par, -d.get("A", np.zeros((n, n))), d.get("B"), d.get("C"), d.get("D")))
    N0 = 1j * float(omega) * np.eye(n) - shift["A"]
    return _resolvent_lft(N0, shift["B"].astype(complex), shift["C"].astype(complex), shift["D"], aff,
                          check=check, what=f"state-space model at {omega:g} rad/s")


def speed_band_lft(
    model: StructuralModel, omega: float, radius: float, *, check: bool = True
) -> UncertainLFT:
    """Influence coefficients over a speed band ``Omega in [omega - radius, omega + radius]``.

    Uses the first-order descriptor form ``[[j W I, -I], [K, j W M + C + W G]] [q; v] = [0; B u]``
    (``v = j W q``), which is affine in the speed ``W`` and in stiffness and damping
    parameters; the speed is an extra repeated real scalar named ``"speed"``.

    Raises
    ------
    ParameterError
        If a mass parameter is uncertain (its product with the speed is not affine).
    """
    if radius <= 0:
        raise ParameterError(f"speed band radius: expected > 0 rad/s, got {radius:g}")
    pencil = band_pencil(model)
    speed = RealParameter("speed", omega, omega - radius, omega + radius)
    N0 = pencil.N0 + omega * pencil.N1
    return _resolvent_lft(N0, pencil.B, pencil.C, None, [_AffineTerm(speed, pencil.N1), *pencil.terms],
                          check=check, what=f"plant over {omega - radius:g}..{omega + radius:g} rad/s")


@dataclass(frozen=True)
class BandPencil:
    """The first-order descriptor form of a structural model, affine in the speed ``W``.

    ``N(W) = N0 + W N1`` with ``N0 = [[0, -I], [K, C]]``, ``N1 = [[j I, 0], [0, j M + G]]``
    acting on ``[q; v]`` (``v = j W q``); ``T(W) = C N(W)^-1 B``. ``terms`` are the
    stiffness and damping parameters, affine in ``N0`` (matrices at the parameter centres).
    """

    N0: np.ndarray
    N1: np.ndarray
    B: np.ndarray
    C: np.ndarray
    terms: tuple[_AffineTerm, ...]


def band_pencil(model: StructuralModel) -> BandPencil:
    """The speed-affine descriptor form of ``model`` (see :class:`BandPencil`).

    Raises
    ------
    ParameterError
        If a mass parameter is uncertain (its product with the speed is not affine).

    Examples
    --------
    >>> from robustgain.plants import two_mass_example
    >>> model = two_mass_example()
    >>> p = band_pencil(model)
    >>> T = p.C @ np.linalg.solve(p.N0 + 1.2 * p.N1, p.B)
    >>> bool(np.allclose(T, model.influence(1.2, {"k1": 1.0})))
    True
    """
    if any(t.matrix == "mass" for t in model.parameters):
        raise ParameterError("speed band with an uncertain mass is not supported (bilinear in speed)")
    n = model.n_dof
    centres = {t.parameter.name: t.parameter.center for t in model.parameters}
    M, Cd, K = model.matrices(centres)
    Gy = np.zeros((n, n)) if model.gyro is None else model.gyro
    I, Z = np.eye(n), np.zeros((n, n))
    terms = []
    for t in model.parameters:
        dN = np.block([[Z, Z], [t.direction, Z]]) if t.matrix == "stiffness" else np.block(
            [[Z, Z], [Z, t.direction]])
        terms.append(_AffineTerm(t.parameter, dN))
    return BandPencil(
        N0=np.block([[Z, -I], [K, Cd]]).astype(complex),
        N1=np.block([[1j * I, Z], [Z, 1j * M + Gy]]),
        B=np.vstack([np.zeros_like(model.inputs), model.inputs]).astype(complex),
        C=np.hstack([model.outputs, np.zeros_like(model.outputs)]).astype(complex),
        terms=tuple(terms),
    )


def influence_lft(
    T_hat: np.ndarray,
    *,
    element_radius: np.ndarray | float | None = None,
    full_block: Mapping[str, Any] | None = None,
) -> UncertainLFT:
    """Measured influence coefficients with bounded errors.

    Parameters
    ----------
    T_hat : ndarray, shape (n, m)
        Measured (estimated) influence coefficients.
    element_radius : array_like or float, optional
        Complex error disc radius per element: ``T_jk = T_hat_jk + r_jk delta_jk``,
        ``|delta_jk| <= 1`` (one complex scalar block per nonzero radius).
    full_block : dict, optional
        ``{"kind": "additive", "left": W1, "right": W2}`` for ``T = T_hat + W1 Delta W2``,
        or ``{"kind": "input", "weight": w}`` for ``T = T_hat (I + w Delta)``, or
        ``{"kind": "output", "weight": w}`` for ``T = (I + w Delta) T_hat``;
        ``Delta`` a full complex block, ``sigma_max(Delta) <= 1``.

    Examples
    --------
    >>> g = influence_lft(np.array([[1.0, 2.0]]), element_radius=0.1)
    >>> str(g.structure)
    'c1 c1'
    """
    T_hat = np.atleast_2d(np.asarray(T_hat, dtype=complex))
    if not np.all(np.isfinite(T_hat)):
        raise InputError("T_hat: contains NaN or infinite entries")
    n, m = T_hat.shape
    if (element_radius is None) == (full_block is None):
        raise InputError("influence uncertainty: give exactly one of element_radius or full_block")
    if element_radius is not None:
        R = np.broadcast_to(np.asarray(element_radius, dtype=float), (n, m))
        if not np.all(np.isfinite(R)) or np.any(R < 0):
            raise ParameterError("element_radius: expected finite radii >= 0")
        idx = [(j, k) for j in range(n) for k in range(m) if R[j, k] > 0]
        if not idx:
            raise ParameterError("element_radius: every radius is zero; nothing is uncertain")
        G12 = np.zeros((len(idx), m), complex)
        G21 = np.zeros((n, len(idx)), complex)
        params = []
        for i, (j, k) in enumerate(idx):
            G12[i, k] = 1.0
            G21[j, i] = R[j, k]
            params.append(ComplexParameter(f"T{j + 1}{k + 1}", T_hat[j, k], R[j, k]))
        s = BlockStructure(tuple(Block("complex", 1, 1) for _ in idx))
        return UncertainLFT(np.zeros((len(idx), len(idx))), G12, G21, T_hat, s, tuple(params))
    kind = full_block.get("kind")
    if kind == "additive":
        W1 = np.atleast_2d(np.asarray(full_block.get("left", np.eye(n)), complex))
        W2 = np.atleast_2d(np.asarray(full_block.get("right", np.eye(m)), complex))
        if W1.shape[0] != n or W2.shape[1] != m:
            raise InputError(f"full_block: left must have {n} rows and right {m} columns")
        s = BlockStructure((Block("full", W1.shape[1], W2.shape[0]),))
        return UncertainLFT(np.zeros((W2.shape[0], W1.shape[1])), W2, W1, T_hat, s)
    if kind in ("input", "output"):
        w = full_block.get("weight")
        if w is None or not np.isfinite(float(np.abs(w))) or float(np.abs(w)) < 0:
            raise ParameterError("full_block.weight: expected a finite number >= 0")
        w = complex(w)
        if kind == "input":
            s = BlockStructure((Block("full", m, m),))
            return UncertainLFT(np.zeros((m, m)), np.eye(m), w * T_hat, T_hat, s)
        s = BlockStructure((Block("full", n, n),))
        return UncertainLFT(np.zeros((n, n)), T_hat, w * np.eye(n), T_hat, s)
    raise InputError(f"full_block.kind: expected additive, input or output, got {kind!r}")
