"""Adversarial tests of robustgain.mu.verified, the rigorous proof of the mu LMI.

The reference is exact: every float is a dyadic rational, so the LMI matrix of the
floating-point inputs is computed exactly in Gaussian integers (Python ints) and its
positive definiteness decided by Sylvester's criterion (leading principal minors,
fraction-free Bareiss elimination). Boundary values of ``beta^2`` are computed with
mpmath at 200 bits.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import scipy.linalg
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robustgain.errors import InputError
from robustgain.mu import mu_upper_bound
from robustgain.mu.verified import prove_upper_bound, proven_lmi_margin
from robustgain.uncertainty import Block, BlockStructure

_EXAMPLES = __import__("pathlib").Path(__file__).resolve().parent.parent / "examples"


# ----------------------------------------------------------------------------- exact reference
def _int_matrix(A: np.ndarray) -> tuple[list[list[tuple[int, int]]], int]:
    """``(A * 2^k as Gaussian integers, k)``: exact for any float matrix."""
    A = np.asarray(A, dtype=complex)
    k = 0
    for x in np.concatenate([A.real.ravel(), A.imag.ravel()]):
        if x != 0:
            den = float(x).as_integer_ratio()[1]
            k = max(k, den.bit_length() - 1)
    rows = []
    for row in A:
        out = []
        for z in row:
            re = float(z.real).as_integer_ratio()
            im = float(z.imag).as_integer_ratio()
            out.append((re[0] * (1 << k) // re[1], im[0] * (1 << k) // im[1]))
        rows.append(out)
    return rows, k


def _mul(A, B):
    n, m, p = len(A), len(B), len(B[0])
    out = []
    for i in range(n):
        row = []
        for j in range(p):
            re = im = 0
            for t in range(m):
                a, b = A[i][t]
                c, d = B[t][j]
                re += a * c - b * d
                im += a * d + b * c
            row.append((re, im))
        out.append(row)
    return out


def _ct(A):
    return [[(A[j][i][0], -A[j][i][1]) for j in range(len(A))] for i in range(len(A[0]))]


def _lin(terms):
    """``sum_i c_i 2^(-k_i) X_i`` for integer matrices ``X_i``, scaled to a common ``2^-K``: ``(Y, K)``."""
    K = max(k for _, _, k in terms)
    n, m = len(terms[0][1]), len(terms[0][1][0])
    out = [[(0, 0)] * m for _ in range(n)]
    for c, X, k in terms:
        sh = K - k
        for i in range(n):
            for j in range(m):
                re, im = X[i][j]
                if c == 1:
                    re, im = re, im
                elif c == -1:
                    re, im = -re, -im
                elif c == 1j:
                    re, im = -im, re
                elif c == -1j:
                    re, im = im, -re
                out[i][j] = (out[i][j][0] + (re << sh), out[i][j][1] + (im << sh))
    return out, K


class _ExactLMI:
    """``A(beta2) = beta2 D_R - M^H D_L M - j (G M - M^H G^H)`` of the floats, exactly."""

    def __init__(self, M, DL, DR, G) -> None:
        Mi, km = _int_matrix(M)
        Li, kl = _int_matrix(DL)
        self.R, self.kr = _int_matrix(DR)
        Gi, kg = _int_matrix(G)
        X = _mul(_ct(Mi), _mul(Li, Mi))
        W = _mul(Gi, Mi)
        self.rest = [(-1, X, 2 * km + kl), (-1j, W, kg + km), (1j, _ct(W), kg + km)]

    def __call__(self, beta2: float):
        """``(Y, K)`` with ``Y = 2^K * 2 He(A)`` (Gaussian integers)."""
        (bn, bd) = float(beta2).as_integer_ratio()
        kb = bd.bit_length() - 1
        Rb = [[(bn * a, bn * b) for a, b in row] for row in self.R]
        A, K = _lin([(1, Rb, kb + self.kr), *self.rest])
        return _lin([(1, A, K), (1, _ct(A), K)])  # A + A^H = 2 He(A)


def _exact_lmi(M, DL, DR, G, beta2):
    return _ExactLMI(M, DL, DR, G)(beta2)


def _exact_herm(D):
    Di, k = _int_matrix(D)
    return _lin([(1, Di, k), (1, _ct(Di), k)])


def _minus(A, tau: float, D=None):
    """An integer matrix that is a positive multiple of ``A - tau D`` (``D = diag(A)`` if None).

    ``A`` and ``D`` are ``(matrix, K)`` pairs from :func:`_exact_lmi` / :func:`_exact_herm`.
    """
    (Y, KA) = A
    tn, td = float(tau).as_integer_ratio()
    if D is None:
        Z, KD = [[Y[i][i] if i == j else (0, 0) for j in range(len(Y))] for i in range(len(Y))], KA
    else:
        Z, KD = D
    K = max(KA, KD)
    a, d = td << (K - KA), tn << (K - KD)
    return [[(Y[i][j][0] * a - d * Z[i][j][0], Y[i][j][1] * a - d * Z[i][j][1])
             for j in range(len(Y))] for i in range(len(Y))]


def _exact_pd(A) -> bool:
    """Sylvester: a Hermitian Gaussian-integer matrix is PD iff its leading minors are > 0 (Bareiss)."""
    n = len(A)
    X = [list(r) for r in A]
    prev = 1
    for k in range(n):
        piv = X[k][k]
        assert piv[1] == 0  # leading minors of a Hermitian matrix are real
        if piv[0] <= 0:
            return False
        p = piv[0]
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                a, b = X[i][j]
                c, d = X[i][k]
                e, f = X[k][j]
                re = a * p - (c * e - d * f)
                im = b * p - (c * f + d * e)
                assert re % prev == 0 and im % prev == 0
                X[i][j] = (re // prev, im // prev)
        prev = p
    return True


def _scale_matrix(M, DL, DR, G, beta2) -> np.ndarray:
    """The magnitudes the floating-point formation works with, ``S T S`` with ``S = diag(A)^(-1/2)``."""
    aM = np.abs(M)
    T = abs(beta2) * np.abs(DR) + aM.T @ np.abs(DL) @ aM + np.abs(G) @ aM + (np.abs(G) @ aM).T
    X = M.conj().T @ DL @ M + 1j * (G @ M - (G @ M).conj().T)
    d = np.real(np.diag(beta2 * DR - X))
    return T / np.sqrt(np.abs(np.outer(d, d)) + 1e-300)


# ----------------------------------------------------------------------------- exact cases
I1 = np.eye(1)
Z1 = np.zeros((1, 1))


def test_one_by_one_at_the_rounding_boundary() -> None:
    M = np.array([[3.0 + 4.0j]])  # |m|^2 = 25 exactly
    assert proven_lmi_margin(M, I1, I1, Z1, 25.0) == -math.inf  # A = 0 exactly
    assert proven_lmi_margin(M, I1, I1, Z1, math.nextafter(25.0, 0.0)) == -math.inf  # A < 0 by one ulp
    b2 = 25.0 * (1 + 1e-12)
    m = proven_lmi_margin(M, I1, I1, Z1, b2)
    assert 0 < m <= b2 - 25.0  # a lower bound of the exact margin
    assert m >= 0.99 * (b2 - 25.0)
    got, margin = prove_upper_bound(M, I1, I1, Z1, 25.0)
    assert 25.0 < got <= 25.0 * (1 + 1e-12) and 0 < margin <= got - 25.0


def test_zero_matrix_and_zero_start() -> None:
    M = np.zeros((2, 3))
    b2, m = prove_upper_bound(M, np.eye(2), np.eye(3), np.zeros((3, 2)), 0.0)
    assert 0 < b2 < 1e-200 and 0 < m <= b2  # A = b2 I: any b2 > 0 works, and a tiny one is found
    assert proven_lmi_margin(M, np.eye(2), np.eye(3), np.zeros((3, 2)), 0.0) == -math.inf
    assert proven_lmi_margin(M, np.eye(2), np.eye(3), np.zeros((3, 2)), 2.0) == pytest.approx(2.0, rel=1e-8)


def test_non_square_full_block_is_sigma_max() -> None:
    rng = np.random.default_rng(1)
    M = rng.standard_normal((2, 5)) + 1j * rng.standard_normal((2, 5))  # one f5x2 block: mu = sigma_max
    smax2 = mpmath.mpf(0)
    with mpmath.workprec(200):
        Mm = mpmath.matrix(M.tolist())
        smax2 = max(mpmath.eigh(Mm.H * Mm, eigvals_only=True))
    b_below = float(smax2)
    if mpmath.mpf(b_below) >= smax2:
        b_below = math.nextafter(b_below, 0.0)
    args = (M, np.eye(2), np.eye(5), np.zeros((5, 2)))
    assert proven_lmi_margin(*args, b_below) == -math.inf
    b2, _ = prove_upper_bound(*args, b_below)
    assert mpmath.mpf(b2) > smax2 and (b2 - b_below) / b_below < 1e-11


def test_nearly_singular_D() -> None:
    M = np.array([[0.3, 0.1j], [0.2, -0.4]])
    G0 = np.zeros((2, 2))
    for eps, pd in [(1e-9, True), (1e-13, True), (0.0, False), (-1e-15, False), (-1e-9, False)]:
        D = np.array([[1.0, 1.0 - eps], [1.0 - eps, 1.0]])
        exact = _exact_pd(_exact_herm(D)[0])
        assert exact == (eps > 0)
        b2, m = prove_upper_bound(M, D, D, G0, 1.0)
        if pd:
            assert math.isfinite(b2) and m > 0
            # He A at the proved value is PD in exact arithmetic
            assert _exact_pd(_exact_lmi(M, D, D, G0, b2)[0])
        else:
            assert (b2, math.isnan(m)) == (math.inf, True)
            assert proven_lmi_margin(M, D, D, G0, 1e6) == -math.inf


def test_corrupted_D_with_one_negative_eigenvalue_is_refused() -> None:
    rng = np.random.default_rng(3)
    V, _ = np.linalg.qr(rng.standard_normal((4, 4)) + 1j * rng.standard_normal((4, 4)))
    D = (V * np.array([1.0, 2.0, 5.0, -1e-6])) @ V.conj().T
    D = 0.5 * (D + D.conj().T)
    M = 0.1 * (rng.standard_normal((4, 4)) + 1j * rng.standard_normal((4, 4)))
    assert not _exact_pd(_exact_herm(D)[0])
    for DL, DR in [(D, np.eye(4)), (np.eye(4), D), (D, D)]:
        assert prove_upper_bound(M, DL, DR, np.zeros((4, 4)), 1.0)[0] == math.inf
        assert proven_lmi_margin(M, DL, DR, np.zeros((4, 4)), 1e8) == -math.inf


def test_non_hermitian_D_is_its_hermitian_part() -> None:
    M = np.array([[0.5, 0.25], [0.0, 0.5]])
    D = np.array([[1.0, 0.3 + 0.2j], [0.1, 1.0]])  # He(D) is PD; D itself is not Hermitian
    b2, _ = prove_upper_bound(M, D, D, np.zeros((2, 2)), 0.1)
    assert math.isfinite(b2) and _exact_pd(_exact_lmi(M, D, D, np.zeros((2, 2)), b2)[0])


def _ab13md_scalings():
    M = np.load(_EXAMPLES / "ab13md.npy")
    s = BlockStructure.parse("r1 r1 f2 c1 c1")
    ub = mu_upper_bound(M, s)
    sc = ub.scalings
    return M, ub, sc.D_left(), sc.D_right(), sc.G_matrix()


def _boundary(M, DL, DR, G) -> float:
    X = M.conj().T @ DL @ M + 1j * (G @ M - (G @ M).conj().T)
    return float(scipy.linalg.eigh(0.5 * (X + X.conj().T), 0.5 * (DR + DR.conj().T), eigvals_only=True)[-1])


def test_corrupted_G_is_refused() -> None:
    M, ub, DL, DR, G = _ab13md_scalings()
    assert np.any(G), "AB13MD's scalings use G on the real blocks"
    b2 = ub.value**2 * (1 + 1e-9)
    assert proven_lmi_margin(M, DL, DR, G, b2) > 0
    assert _boundary(M, DL, DR, -G) > 1.01 * b2  # flipping G makes the LMI indefinite at b2
    assert proven_lmi_margin(M, DL, DR, -G, b2) == -math.inf
    assert not _exact_pd(_exact_lmi(M, DL, DR, -G, b2)[0])


@pytest.mark.parametrize("case", ["ab13md", "c1x8", "r1 c1 f2 r2", "f3x2 c1 r1"])
def test_real_mu_problems(case: str) -> None:
    if case == "ab13md":
        M, ub, DL, DR, G = _ab13md_scalings()
    else:
        s = BlockStructure.parse("c1 " * 8 if case == "c1x8" else case)
        rng = np.random.default_rng(11)
        M = rng.standard_normal(s.matrix_shape) + 1j * rng.standard_normal(s.matrix_shape)
        ub = mu_upper_bound(M, s)
        DL, DR, G = ub.scalings.D_left(), ub.scalings.D_right(), ub.scalings.G_matrix()
    b2 = ub.value**2 * (1 + 1e-9)
    got, m = prove_upper_bound(M, DL, DR, G, b2)
    assert got == b2 and m > 0  # no raise needed at the reported value (1 + 1e-9)
    assert _exact_pd(_exact_lmi(M, DL, DR, G, got)[0])
    # from the floating-point boundary (largest generalised eigenvalue), the raise is tiny
    lam = _boundary(M, DL, DR, G)
    got, m = prove_upper_bound(M, DL, DR, G, lam)
    raise_rel = got / lam - 1
    print(f"{case}: proof raised the eigenvalue boundary by {raise_rel:.2e} (relative), margin {m:.2e}")
    assert 0 <= raise_rel < 1e-10 and m > 0
    assert _exact_pd(_exact_lmi(M, DL, DR, G, got)[0])


@pytest.mark.parametrize("power", [4, 8])
def test_entries_spanning_many_decades(power: int) -> None:
    # a diagonal similarity L M L^-1 with L spanning 10^-power..10^power, and D = L^2 D0: the
    # normalised LMI is the same, so the verdict must not change
    rng = np.random.default_rng(power)
    n = 5
    M0 = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
    ell = 10.0 ** np.linspace(-power, power, n)
    M = (ell[:, None] * M0) / ell[None, :]
    D = np.diag(1.0 / ell**2)
    lam0 = _boundary(M0, np.eye(n), np.eye(n), np.zeros((n, n)))
    assert np.abs(M).max() / np.abs(M).min() > 10.0 ** (2 * power - 1)
    for b2, ok in [(lam0 * (1 + 1e-9), True), (lam0 * (1 - 1e-9), False)]:
        m0 = proven_lmi_margin(M0, np.eye(n), np.eye(n), np.zeros((n, n)), b2)
        m = proven_lmi_margin(M, D, D, np.zeros((n, n)), b2)
        assert (m0 > 0, m > 0) == (ok, ok)
        assert _exact_pd(_exact_lmi(M, D, D, np.zeros((n, n)), b2)[0]) == ok
        if ok:
            assert m == pytest.approx(m0, rel=1e-3)


def test_bad_input() -> None:
    I2 = np.eye(2)
    with pytest.raises(InputError, match="D_L"):
        proven_lmi_margin(np.ones((2, 2)), np.eye(3), I2, I2, 1.0)
    with pytest.raises(InputError, match="G"):
        proven_lmi_margin(np.ones((2, 3)), I2, np.eye(3), I2, 1.0)
    with pytest.raises(InputError, match="M"):
        prove_upper_bound(np.array([[np.nan]]), I1, I1, Z1, 1.0)
    with pytest.raises(InputError, match="beta2"):
        proven_lmi_margin(np.ones((1, 1)), I1, I1, Z1, float("inf"))


# ----------------------------------------------------------------------------- property test
_EPS = [-1e-3, -1e-9, -1e-13, 0.0, 1e-15, 1e-13, 1e-11, 1e-9, 1e-6, 1e-2, 1.0]


@st.composite
def _cases(draw: st.DrawFn):
    nb = draw(st.integers(1, 3))
    blocks = []
    for _ in range(nb):
        kind = draw(st.sampled_from(["real", "complex", "full"]))
        p = draw(st.integers(1, 2))
        q = draw(st.integers(1, 2)) if kind == "full" else p
        blocks.append(Block(kind, p, q))
    s = BlockStructure(tuple(blocks))
    P, Q = s.delta_shape
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    spread = draw(st.sampled_from([0.0, 2.0, 4.0]))  # decades of the similarity (entries up to 10^(2 spread))
    M = rng.standard_normal((Q, P)) + (1j * rng.standard_normal((Q, P)) if draw(st.booleans()) else 0)
    lr = 10.0 ** rng.uniform(-spread, spread, len(blocks))
    DL = np.zeros((Q, Q), complex)
    DR = np.zeros((P, P), complex)
    G = np.zeros((P, Q), complex)
    cond = draw(st.sampled_from([1.0, 1e4, 1e10]))
    for b, rs, cs, w in zip(s.blocks, s.row_slices(), s.col_slices(), lr):
        M[cs, :] *= w
        M[:, rs] /= w
        if b.is_scalar and b.rows > 1:
            V, _ = np.linalg.qr(rng.standard_normal((b.rows, b.rows)) + 1j * rng.standard_normal((b.rows, b.rows)))
            d = (V * np.geomspace(1.0, 1.0 / cond, b.rows)) @ V.conj().T
            d = 0.5 * (d + d.conj().T) / w**2
            DR[rs, rs] = d
            DL[cs, cs] = d
        else:
            DR[rs, rs] = np.eye(b.rows) / w**2
            DL[cs, cs] = np.eye(b.cols) / w**2
        if b.kind == "real" and draw(st.booleans()):
            g = rng.standard_normal((b.rows, b.rows)) + 1j * rng.standard_normal((b.rows, b.rows))
            G[rs, cs] = 0.5 * (g + g.conj().T) * 10.0 ** rng.uniform(-2, 1) / w**2
    corrupt = draw(st.sampled_from(["none"] * 6 + ["D", "G"]))
    if corrupt == "D":
        i = int(rng.integers(P))
        DR[i, i] = -abs(DR[i, i]) * 1e-3 if P > 1 else -DR[i, i]
    if corrupt == "G":
        G = -G * 3.0
    try:
        lam = _boundary(M, DL, DR, G)
    except (np.linalg.LinAlgError, ValueError):
        lam = float(np.linalg.norm(M, 2) ** 2)
    return M, DL, DR, G, lam


@settings(max_examples=300, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(_cases())
def test_verdict_agrees_with_exact_arithmetic(case) -> None:
    # 300 examples x 11 values of beta2 around the boundary = 3300 verdicts
    M, DL, DR, G, lam = case
    exact = _ExactLMI(M, DL, DR, G)
    dl, dr = _exact_herm(DL), _exact_herm(DR)
    d_pd = _exact_pd(dl[0]) and _exact_pd(dr[0])
    d_tight = d_pd and all(_exact_pd(_minus(d, 1e-8)) for d in (dl, dr))
    for eps in _EPS:
        beta2 = lam * (1 + eps)
        m = proven_lmi_margin(M, DL, DR, G, beta2)
        b2, mb = prove_upper_bound(M, DL, DR, G, beta2)
        A = exact(beta2)
        # soundness: never claim what exact arithmetic denies
        if m > 0:
            assert d_pd and _exact_pd(A[0])
            assert _exact_pd(_minus(A, m, dr))  # A - m D_R > 0: m is a lower bound
        if math.isfinite(b2):
            assert d_pd and b2 >= beta2 and mb > 0
            A2 = exact(b2)
            assert _exact_pd(A2[0]) and _exact_pd(_minus(A2, mb, dr))
        # tightness: a margin of 1e-8 (relative to the equilibrated magnitudes) is always proved
        if d_tight:
            assert math.isfinite(b2)
            tau = 1e-8 * max(1.0, float(np.abs(_scale_matrix(M, DL, DR, G, beta2)).sum(axis=1).max()))
            if tau < 0.5 and _exact_pd(_minus(A, tau)):
                assert m > 0
                assert b2 == beta2


_SPAN = st.one_of(st.just(0.0), st.floats(1e-8, 1e8), st.floats(-1e8, -1e-8))  # 0 or 1e-8 <= |x| <= 1e8


@settings(max_examples=700, deadline=None, derandomize=True)
@given(_SPAN, _SPAN, st.floats(1e-8, 1e8), st.floats(1e-8, 1e8), _SPAN)
def test_one_by_one_verdicts(mr: float, mi: float, dl: float, dr: float, g: float) -> None:
    # 700 examples x 11 values of beta2 = 7700 verdicts. 1 x 1: A = b dr - |m|^2 dl + 2 g Im(m)
    m = complex(mr, mi)
    M, DL, DR, G = np.array([[m]]), np.array([[dl]]), np.array([[dr]]), np.array([[g]])
    exact = _ExactLMI(M, DL, DR, G)
    lam = (abs(m) ** 2 * dl - 2 * g * m.imag) / dr
    for eps in _EPS:
        beta2 = lam * (1 + eps) if lam != 0 else eps
        pm = proven_lmi_margin(M, DL, DR, G, beta2)
        A = exact(beta2)
        a = Fraction(A[0][0][0][0], 2 ** (A[1] + 1))  # A itself
        if pm > 0:
            assert a > 0 and a - Fraction(pm) * Fraction(dr) > 0
        scale = Fraction(abs(beta2) * dr) + Fraction(abs(m) ** 2 * dl) + Fraction(2 * abs(g * m))
        if a > Fraction(1e-8) * scale:
            assert pm > 0
