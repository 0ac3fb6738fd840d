"""Write ``examples/ab13md.npy``: the 6 x 6 complex matrix of the SLICOT AB13MD example.

Source: SLICOT reference documentation of AB13MD ("Program Data" of the example,
https://www.slicot.org, routine AB13MD), with the block structure
``NBLOCK = [1 1 2 1 1]``, ``ITYPE = [1 1 2 2 2]`` (real 1, real 1, full 2, complex 1,
complex 1; robustgain: ``"r1 r1 f2 c1 c1"``, mussv BLK ``[[-1,0],[-1,0],[2,2],[1,0],[1,0]]``).
The published upper bound is ``BOUND = 41.74753408``.

Run from the project root: ``.venv/bin/python examples/make_ab13md.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

R1 = [-1 + 6j, 2 - 3j, 3 + 8j, 3 + 8j, -5 - 9j, -6 + 2j]
R2 = [4 + 2j, -2 + 5j, -6 - 7j, -4 + 11j, 8 - 7j, 12 - 1j]
R3 = [5 - 4j, -4 - 8j, 1 - 3j, -6 + 14j, 2 - 5j, 4 + 16j]
BLOCKS = "r1 r1 f2 c1 c1"
PUBLISHED_UPPER = 41.74753408


def ab13md_matrix() -> np.ndarray:
    """The AB13MD example matrix ``Z = [r1; r2; r3; r1; r2; r3]`` (complex 6 x 6)."""
    return np.array([R1, R2, R3, R1, R2, R3], dtype=complex)


def main() -> Path:
    out = Path(__file__).resolve().parent / "ab13md.npy"
    np.save(out, ab13md_matrix())
    return out


if __name__ == "__main__":
    print(main())
