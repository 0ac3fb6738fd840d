"""Gradient and Hessian of ``-logdet F(z)`` for the scaling LMI from small matrices (internal).

The LMI step of :mod:`robustgain.mu.upper` has ``F(z) = s I + t D_R - Mt^H D_L Mt
- j(G Mt - Mt^H G^H)``, affine in the coordinates ``z`` of the D and G blocks. Writing each
coefficient matrix as a sum of terms ``c X^H e Z`` with ``X, Z`` one of the row maps
``S_a`` (rows ``R_a`` of the identity: the block's rows of ``Delta``) or ``N_a`` (rows
``C_a`` of ``Mt``) and ``e`` a basis matrix of the block (or the identity for scalar blocks
of size one and for full blocks), the barrier derivatives are

    g_k = -tr(W F_k) = -sum_tau c_tau tr(e K(Z, X)_aa),
    H_kl = tr(W F_k W F_l) = sum_{tau, sigma} c_tau c_sigma tr(e K(Z_tau, X_sigma)_ab e' K(Z_sigma, X_tau)_ba),

with ``W = F^-1`` and ``K(Z, X) = Z W X^H``, i.e. blocks of the four matrices ``W``,
``W Mt^H``, ``Mt W`` and ``Mt W Mt^H``. Forming them costs ``O(P^3)``; the Hessian then
needs only elementwise products and block sums for the identity-type parameters (one per
block) and small Kronecker contractions for the matrix-type ones (repeated scalar blocks of
size ``r > 1``: ``r^2`` parameters for D and for G). The direct form ``V_k = W F_k`` costs
``O(m P^3 + m^2 P^2)`` for ``m`` parameters. ``tests/test_mu_hessian.py`` checks both agree.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robustgain.uncertainty import BlockStructure

__all__ = ["HessianLayout"]

# term kinds: (X, Z) with "s" = S_a (identity rows R_a), "n" = N_a (rows C_a of Mt)
_D_TERMS = (("s", "s"), ("n", "n"))  # D: t S^H e S - N^H e N
_G_TERMS = (("s", "n"), ("n", "s"))  # G: -j S^H e N + j N^H e S


@dataclass(frozen=True)
class _Group:
    """The parameters of one block of D or G."""

    block: int
    index: np.ndarray  # positions in z
    basis: np.ndarray | None  # (n, r, r) Hermitian basis; None: identity (one parameter)
    is_g: bool


class HessianLayout:
    """Index bookkeeping of one block structure; :meth:`derivatives` evaluates at ``W``."""

    def __init__(self, s: BlockStructure, d_index: list[np.ndarray], g_index: list[np.ndarray | None],
                 basis: Callable[[int], np.ndarray], m: int) -> None:
        self.structure = s
        self.m = m
        self.r_start = np.array([sl.start for sl in s.row_slices()])
        self.c_start = np.array([sl.start for sl in s.col_slices()])
        self.rows = s.row_slices()
        self.cols = s.col_slices()
        groups: list[_Group] = []
        for a, (b, di) in enumerate(zip(s, d_index)):
            groups.append(_Group(a, di, None if len(di) == 1 else basis(b.rows), False))
        for a, (b, gi) in enumerate(zip(s, g_index)):
            if gi is not None:
                groups.append(_Group(a, gi, None if len(gi) == 1 else basis(b.rows), True))
        self.groups = groups
        nb = len(s)
        # identity-type parameters, vectorised: the D parameter of every block with a 1-parameter D,
        # the G parameter of every real block of size one
        self.id_d = np.array([g.block for g in groups if g.basis is None and not g.is_g], int)
        self.id_d_pos = np.array([g.index[0] for g in groups if g.basis is None and not g.is_g], int)
        self.id_g = np.array([g.block for g in groups if g.basis is None and g.is_g], int)
        self.id_g_pos = np.array([g.index[0] for g in groups if g.basis is None and g.is_g], int)
        self.matrix_groups = [g for g in groups if g.basis is not None]
        self.nb = nb
        # for the traces of (n, s) / (s, n) terms of size-one real blocks: their single entries
        self.g_r = np.array([self.rows[a].start for a in self.id_g], int)
        self.g_c = np.array([self.cols[a].start for a in self.id_g], int)

    # ---------------------------------------------------------------------------------------
    def _big(self, W: np.ndarray, Mt: np.ndarray) -> dict[tuple[str, str], np.ndarray]:
        """``K(Z, X) = Z W X^H`` as full matrices, keyed by ``(Z, X)``."""
        Y = Mt @ W  # (N, S): Mt W
        Om = Y @ Mt.conj().T  # (N, N)
        Yh = W @ Mt.conj().T  # (S, N): W Mt^H (W need not be Hermitian here: W^2 for the s row)
        return {("s", "s"): W, ("s", "n"): Yh, ("n", "s"): Y, ("n", "n"): Om}

    def _sub(self, big: dict, z: str, x: str, a: int, b: int) -> np.ndarray:
        rows = self.rows[a] if z == "s" else self.cols[a]
        cols = self.rows[b] if x == "s" else self.cols[b]
        return big[(z, x)][rows, cols]

    def _reduce(self, X: np.ndarray, z: str, x: str) -> np.ndarray:
        X = np.add.reduceat(X, self.r_start if z == "s" else self.c_start, axis=0)
        return np.add.reduceat(X, self.r_start if x == "s" else self.c_start, axis=1)

    def _coef(self, group_is_g: bool, term: tuple[str, str], t: float) -> complex:
        if group_is_g:
            return -1j if term == ("s", "n") else 1j
        return t if term == ("s", "s") else -1.0

    def traces(self, big: dict, t: float) -> np.ndarray:
        """``sum_tau c_tau tr(e K(Z, X)_aa)`` for every parameter (the gradient is minus this at W)."""
        out = np.zeros(self.m, complex)
        if len(self.id_d):
            dW = np.add.reduceat(np.diagonal(big[("s", "s")]), self.r_start)
            dO = np.add.reduceat(np.diagonal(big[("n", "n")]), self.c_start)
            out[self.id_d_pos] += t * dW[self.id_d] - dO[self.id_d]
        if len(self.id_g):
            # X = S, Z = N: K(N, S)_aa = (Mt W)[C_a, R_a]; X = N, Z = S: K(S, N)_aa = (W Mt^H)[R_a, C_a]
            out[self.id_g_pos] += -1j * big[("n", "s")][self.g_c, self.g_r] + 1j * big[("s", "n")][self.g_r, self.g_c]
        for g in self.matrix_groups:
            terms = _G_TERMS if g.is_g else _D_TERMS
            acc = 0.0
            for x, z in terms:
                acc = acc + self._coef(g.is_g, (x, z), t) * self._sub(big, z, x, g.block, g.block)
            # tr(e_i K) = sum_pq e_i[p, q] K[q, p]
            out[g.index] += np.einsum("ipq,qp->i", g.basis, acc)
        return out

    def hessian(self, big: dict, t: float) -> np.ndarray:
        """``H_kl = tr(W F_k W F_l)`` over the scaling parameters (the s row/column excluded)."""
        m = self.m
        H = np.zeros((m, m), complex)
        # identity-type x identity-type. D terms have X = Z (the same index set on both sides), so
        # tr(K1 K2) is a block sum of an elementwise product; size-one G terms are single entries
        dd, gg = self.id_d, len(self.id_g)
        gidx = {"s": self.g_r, "n": self.g_c}
        if len(dd):
            acc = np.zeros((self.nb, self.nb), complex)
            for x1, z1 in _D_TERMS:
                for x2, z2 in _D_TERMS:
                    c = self._coef(False, (x1, z1), t) * self._coef(False, (x2, z2), t)
                    acc += c * self._reduce(big[(z1, x2)] * big[(z2, x1)].T, z1, x2)
            H[np.ix_(self.id_d_pos, self.id_d_pos)] += acc[np.ix_(dd, dd)]
        if gg:
            gd_acc = np.zeros((gg, self.nb), complex)
            gg_acc = np.zeros((gg, gg), complex)
            for x1, z1 in _G_TERMS:
                c1 = self._coef(True, (x1, z1), t)
                for x2, z2 in _D_TERMS:  # G (rows) x D: sum over the D block's index set
                    c2 = self._coef(False, (x2, z2), t)
                    prod = big[(z1, x2)][gidx[z1], :] * big[(z2, x1)][:, gidx[x1]].T
                    gd_acc += c1 * c2 * np.add.reduceat(prod, self.r_start if x2 == "s" else self.c_start, axis=1)
                for x2, z2 in _G_TERMS:  # G x G: single entries
                    c2 = self._coef(True, (x2, z2), t)
                    gg_acc += c1 * c2 * big[(z1, x2)][np.ix_(gidx[z1], gidx[x2])] * big[(z2, x1)][
                        np.ix_(gidx[z2], gidx[x1])].T
            if len(dd):
                blk = gd_acc[:, dd]
                H[np.ix_(self.id_g_pos, self.id_d_pos)] += blk
                H[np.ix_(self.id_d_pos, self.id_g_pos)] += blk.T
            H[np.ix_(self.id_g_pos, self.id_g_pos)] += gg_acc
        # matrix-type groups against every group
        all_groups = self.groups
        for ga in self.matrix_groups:
            for gb in all_groups:
                if gb.basis is not None and gb.index[0] < ga.index[0]:
                    continue  # matrix x matrix: computed once, mirrored below
                blk = np.zeros((len(ga.index), len(gb.index)), complex)
                for x1, z1 in (_G_TERMS if ga.is_g else _D_TERMS):
                    c1 = self._coef(ga.is_g, (x1, z1), t)
                    for x2, z2 in (_G_TERMS if gb.is_g else _D_TERMS):
                        c2 = self._coef(gb.is_g, (x2, z2), t)
                        K1 = self._sub(big, z1, x2, ga.block, gb.block)
                        K2 = self._sub(big, z2, x1, gb.block, ga.block)
                        if gb.basis is None:  # tr(e_i K1 I K2) = tr(e_i (K1 K2))
                            blk[:, 0] += c1 * c2 * np.einsum("ipq,qp->i", ga.basis, K1 @ K2)
                        else:  # tr(e_i K1 e_j K2) = sum_pq (K2 e_i K1)[p, q] e_j[q, p]
                            L = np.einsum("sp,ipq,qr->isr", K2, ga.basis, K1)
                            blk += c1 * c2 * np.einsum("isr,jrs->ij", L, gb.basis)
                H[np.ix_(ga.index, gb.index)] += blk
                if gb is not ga:
                    H[np.ix_(gb.index, ga.index)] += blk.T
        return H

    def derivatives(self, W: np.ndarray, Mt: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Gradient and Hessian of ``-logdet F`` at ``W = F^-1`` (all ``m`` parameters, s last)."""
        big = self._big(W, Mt)
        grad = -self.traces(big, t).real
        grad[-1] = -float(np.trace(W).real)
        H = self.hessian(big, t).real
        W2 = W @ W
        big2 = self._big(W2, Mt)
        hs = self.traces(big2, t).real
        H[-1, :] = hs
        H[:, -1] = hs
        H[-1, -1] = float(np.vdot(W, W).real)  # tr(W W) for Hermitian W
        return grad, H
