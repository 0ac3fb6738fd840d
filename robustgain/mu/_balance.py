"""Block-scalar Osborne balancing shared by the mu bounds (internal).

``L = diag(l_i I)`` (one scalar per block of ``Delta``, on both the input and the output space
of ``M``) commutes with every ``Delta`` of the structure, so ``L M L^-1`` has the same mu; the
``l_i`` that minimise the Frobenius norm of the off-diagonal blocks make badly scaled problems
well conditioned for the upper bound's LMI and for the lower bound's power iteration.
"""

from __future__ import annotations

import math

import numpy as np

from robustgain.uncertainty import BlockStructure

__all__ = ["osborne_balance"]


def _block_norms(M: np.ndarray, s: BlockStructure) -> np.ndarray:
    """Frobenius norms of the blocks ``M[col slice i, row slice j]`` (``k x k``)."""
    A = np.abs(M) ** 2
    A = np.add.reduceat(A, [c.start for c in s.col_slices()], axis=0)
    A = np.add.reduceat(A, [r.start for r in s.row_slices()], axis=1)
    return np.sqrt(A)


def osborne_balance(M: np.ndarray, s: BlockStructure, sweeps: int = 30) -> np.ndarray:
    """Block-scalar Osborne balancing: ``lam`` minimising the Frobenius norm of ``L M L^-1``."""
    N = _block_norms(M, s) ** 2
    k = len(s)
    lam = np.ones(k)
    if k == 1:
        return lam
    np.fill_diagonal(N, 0.0)
    if k <= 8:  # the same sweeps on Python floats: numpy calls on tiny arrays cost more than the work
        Nl = N.tolist()
        lv = [1.0] * k
        for _ in range(sweeps):
            changed = 0.0
            for i in range(k):
                li2 = lv[i] * lv[i]
                row = sum(Nl[i][j] / (lv[j] * lv[j]) for j in range(k)) * li2
                col = sum(Nl[j][i] * lv[j] * lv[j] for j in range(k)) / li2
                if row > 0 and col > 0:
                    f = (col / row) ** 0.25
                    lv[i] *= f
                    changed = max(changed, abs(math.log(f)))
            if changed < 1e-3:
                break
        lam = np.array(lv)
        lam /= np.exp(np.mean(np.log(lam)))
        return np.clip(lam, 1e-150, 1e150)
    for _ in range(sweeps):
        changed = 0.0
        for i in range(k):
            row = float(np.sum(N[i] / lam**2)) * lam[i] ** 2  # norms^2 of block row i after scaling
            col = float(np.sum(N[:, i] * lam**2)) / lam[i] ** 2
            if row > 0 and col > 0:
                f = (col / row) ** 0.25
                lam[i] *= f
                changed = max(changed, abs(np.log(f)))
        if changed < 1e-3:
            break
    lam /= np.exp(np.mean(np.log(lam)))
    return np.clip(lam, 1e-150, 1e150)
