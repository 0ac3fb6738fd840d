"""Benchmarks of robustgain against its peers (``robustgain bench``, issue 6).

Everything runs in one process on one machine, so the ratios are meaningful even
when the absolute numbers are not (other load on the machine shows in every column
alike). Measured, for each case and each installed solver of the LMI step:

* **mu upper bound** -- wall time per :func:`~robustgain.mu.mu_upper_bound` call
  (median of ``repeats`` calls after one warm-up call), the number of convex solves,
  the solver's own time and the verified bound. Cases: the SLICOT AB13MD example, the
  rate and performance blocks of the two-mass and feed-pump examples at their nominal
  gains, and seeded random mixed structures (real, complex and full blocks) of total
  size 4 ... 64.
* **peers** -- Slycot's ``ab13md`` (Fortran, Fan--Tits--Doyle) on every case whose
  structure it supports (real/complex scalars and square full blocks): time ratio and
  relative bound difference; a *naive baseline* -- a CVXPY problem built anew for
  every bisection step on ``beta`` (to 1e-6 relative), solved by Clarabel, the
  solver status trusted -- and the speed-up over it.
* **scaling** -- exponent ``k`` of ``time ~ size^k`` over the random structures and
  of ``time ~ params^k`` over structures with ``1 ... 8`` real scalar parameters,
  fitted by least squares in log-log; optional plot.
* **synthesis** -- wall time of :func:`~robustgain.aolc.synthesize` to the spec of
  each example (after one warm-up run, which also compiles the A-step problem).
* **Monte Carlo** -- :func:`~robustgain.aolc.simulate_adaptation` on 10,000 sampled
  plants x 200 cycles: plant-cycles per second.
* **parallel efficiency** from 1 to 2 workers: a small point schedule
  (:func:`robustgain.schedule.run_point_schedule`) when that module is available,
  otherwise two independent mu bounds in a ``ProcessPoolExecutor`` versus serially.

**Clocks.** Every timing is taken twice: wall time (``time.perf_counter``) and CPU time of
the process (``time.process_time``: user + system of all its threads, so a call that is
preempted on a loaded machine is not charged for the wait). The peer ratios (ours /
Slycot) and the speed-ups use **CPU time**; wall times are reported beside them. The
parallel efficiency is a wall-time ratio by nature (two workers exist to cut the wall).

Benchmarks are not tests: nothing here asserts a time. ``quick`` and ``smoke`` shrink
the cases (``smoke`` is for the test suite only).

Run it with ``robustgain bench [--quick] [--json out.json]`` or ``run_bench(size="quick")``;
``tests/test_bench.py`` runs the smoke size and checks the fields of the result.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing
import os
import platform
import statistics
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np

from robustgain.files import example_path
from robustgain.uncertainty import Block, BlockStructure

__all__ = [
    "SIZES",
    "fit_exponent",
    "format_table",
    "installed_solvers",
    "naive_mu_upper",
    "plot_scaling",
    "random_structure",
    "run_bench",
    "set_blas_threads",
    "slycot_mu_upper",
    "slycot_supports",
]

#: what each benchmark size runs
SIZES: dict[str, dict[str, Any]] = {
    "full": {"random": (4, 8, 16, 32, 64), "params": tuple(range(1, 9)), "repeats": 5,
             "conic_max": {"CLARABEL": 8, "SCS": 6, "CVXOPT": 8}, "naive_max": 8, "feedpump": True,
             "mc": (10_000, 200), "schedule": True, "parallel_work": 2.0},
    "quick": {"random": (4, 8, 16, 32), "params": (1, 2, 4, 8), "repeats": 3,
              "conic_max": {"CLARABEL": 6, "SCS": 4, "CVXOPT": 6}, "naive_max": 6, "feedpump": True,
              "mc": (10_000, 200), "schedule": False, "parallel_work": 1.0},
    "smoke": {"random": (4, 8), "params": (1, 2), "repeats": 1, "conic_max": {"CLARABEL": 4, "SCS": 2, "CVXOPT": 4},
              "naive_max": 6, "feedpump": False, "mc": (1_000, 20), "schedule": False, "parallel_work": 0.2},
}

_AB13MD_BLOCKS = "r1 r1 f2 c1 c1"


# ----------------------------------------------------------------------------- helpers
def installed_solvers() -> dict[str, bool]:
    """Solvers of the LMI step and whether they can run here.

    Returns
    -------
    dict of str to bool
        ``native`` (always True), ``CLARABEL``, ``SCS``, ``CVXOPT`` (as CVXPY sees them).
    """
    import cvxpy as cp

    have = set(cp.installed_solvers())
    return {"native": True, "CLARABEL": "CLARABEL" in have, "SCS": "SCS" in have, "CVXOPT": "CVXOPT" in have}


def random_structure(total: int, rng: np.random.Generator, kinds: str = "rcf") -> BlockStructure:
    """A random mixed structure of total size ``total``: real and complex scalars, square full blocks.

    Blocks are drawn from ``r1, c1, f1, f2, f3`` (those of ``kinds``), so that Slycot's
    ``ab13md`` supports every structure; the last block is cut to fit.

    Parameters
    ----------
    total : int
        Sum of the block sizes (``P = Q = total``).
    rng : numpy.random.Generator
    kinds : str
        Letters of the block kinds to draw from (``r`` real, ``c`` complex, ``f`` full).

    Returns
    -------
    BlockStructure

    Examples
    --------
    >>> str(random_structure(6, np.random.default_rng(0)))
    'f3 f2 f1'
    """
    pool: list[tuple[Literal["real", "complex", "full"], int]] = [
        ("real", 1), ("complex", 1), ("full", 1), ("full", 2), ("full", 3)]
    pool = [p for p in pool if p[0][0] in kinds]
    blocks: list[Block] = []
    left = total
    while left > 0:
        kind, size = pool[int(rng.integers(len(pool)))]
        size = min(size, left)
        blocks.append(Block(kind, size, size))
        left -= size
    return BlockStructure(tuple(blocks))


def fit_exponent(x: list[float], y: list[float]) -> float:
    """Least-squares slope of ``log y`` against ``log x`` (``nan`` with fewer than two points).

    Parameters
    ----------
    x, y : list of float
        Positive values; non-positive or non-finite pairs are dropped.

    Returns
    -------
    float
        The exponent ``k`` of ``y ~ x^k``.

    Examples
    --------
    >>> round(fit_exponent([1, 2, 4], [3.0, 12.0, 48.0]), 6)
    2.0
    """
    pts = [(math.log(a), math.log(b)) for a, b in zip(x, y) if a > 0 and b > 0 and math.isfinite(b)]
    if len(pts) < 2:
        return float("nan")
    X = np.array([[p[0], 1.0] for p in pts])
    return float(np.linalg.lstsq(X, np.array([p[1] for p in pts]), rcond=None)[0][0])


def slycot_supports(s: BlockStructure) -> bool:
    """Whether Slycot's ``ab13md`` handles ``s``.

    ``ab13md`` takes real blocks of size 1 and full square complex blocks (so ``c1`` is a
    complex scalar, and repeated scalars ``r2``, ``c2`` ... and non-square blocks are out).

    Parameters
    ----------
    s : BlockStructure

    Returns
    -------
    bool
    """
    return all((b.kind in ("real", "complex") and b.rows == 1) or (b.kind == "full" and b.rows == b.cols)
               for b in s)


def slycot_mu_upper(M: np.ndarray, s: BlockStructure) -> float:
    """Slycot's ``ab13md`` upper bound of ``mu_s(M)``.

    Parameters
    ----------
    M : ndarray, shape (n, n)
    s : BlockStructure
        A structure with :func:`slycot_supports`.

    Returns
    -------
    float

    Raises
    ------
    ImportError
        When Slycot is not installed.
    """
    from slycot import ab13md

    nblock = np.array([b.rows for b in s], dtype=np.int64)
    itype = np.array([1 if b.kind == "real" else 2 for b in s], dtype=np.int64)
    return float(ab13md(np.asarray(M, dtype=complex), nblock, itype)[0])


def naive_mu_upper(M: np.ndarray, s: BlockStructure, tol: float = 1e-6) -> tuple[float, int]:
    """The naive baseline: bisection on ``beta``, a new CVXPY problem per step, Clarabel's status trusted.

    Feasibility of ``M^H D M + j(GM - M^H G) - beta^2 D <= 0`` with ``D >= I`` (commuting
    with Delta) and Hermitian ``G`` on the real blocks, bisected on ``[0, sigma_max(M)]``.

    Parameters
    ----------
    M : ndarray, shape ``s.matrix_shape``
    s : BlockStructure
    tol : float
        Relative width of the final bracket.

    Returns
    -------
    beta : float
        Upper end of the bracket (not re-verified: that is the point of the baseline).
    solves : int
        Problems built and solved.
    """
    import cvxpy as cp

    M = np.asarray(M, dtype=complex)
    lo, hi = 0.0, float(np.linalg.norm(M, 2))
    solves = 0
    while hi - lo > tol * hi:
        beta = 0.5 * (lo + hi)
        cons: list[Any] = []
        dl: list[Any] = []
        dr: list[Any] = []
        gs: list[Any] = []
        for b in s:
            if b.is_scalar:
                d = cp.Variable((b.rows, b.rows), hermitian=True) if b.rows > 1 else cp.Variable((1, 1))
                cons.append(d >> np.eye(b.rows))
                dl.append(d)
                dr.append(d)
            else:
                d = cp.Variable()
                cons.append(d >= 1.0)
                dl.append(d * np.eye(b.cols))
                dr.append(d * np.eye(b.rows))
            if b.kind == "real":
                gs.append(cp.Variable((b.rows, b.rows), hermitian=True) if b.rows > 1 else cp.Variable((1, 1)))
            else:
                gs.append(np.zeros((b.rows, b.cols)))
        DL = cp.bmat([[dl[i] if i == j else np.zeros((s.blocks[i].cols, s.blocks[j].cols)) for j in range(len(s))]
                      for i in range(len(s))])
        DR = cp.bmat([[dr[i] if i == j else np.zeros((s.blocks[i].rows, s.blocks[j].rows)) for j in range(len(s))]
                      for i in range(len(s))])
        G = cp.bmat([[gs[i] if i == j else np.zeros((s.blocks[i].rows, s.blocks[j].cols)) for j in range(len(s))]
                     for i in range(len(s))])
        X = M.conj().T @ DL @ M + 1j * (G @ M - (G @ M).H) - beta**2 * DR
        cons.append(0.5 * (X + X.H) << 0)
        prob = cp.Problem(cp.Minimize(0), cons)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                prob.solve(solver=cp.CLARABEL)
                ok = prob.status in ("optimal", "optimal_inaccurate")
            except cp.error.SolverError:
                ok = False
        solves += 1
        if ok:
            hi = beta
        else:
            lo = beta
    return hi, solves


def set_blas_threads(n: int | None) -> dict[str, int]:
    """Set the thread count of every BLAS loaded in this process (threadpoolctl).

    The LMI steps work on small dense matrices, for which a threaded BLAS on a busy
    machine spends most of its time waking threads (measured here: ``zpotrs`` on a
    32 x 32 matrix 16 ms with 2 threads under load, 45 us with 1). The benchmark
    therefore runs with one BLAS thread per process unless told otherwise.

    Parameters
    ----------
    n : int or None
        New thread count; ``None`` only reads the current ones.

    Returns
    -------
    dict
        The counts before the call, by library path (numpy's, scipy's, Slycot's copies).
    """
    from threadpoolctl import threadpool_info, threadpool_limits

    before = {i["filepath"]: int(i["num_threads"]) for i in threadpool_info() if i["user_api"] == "blas"}
    if n is not None:
        threadpool_limits(limits=int(n), user_api="blas")
    return before


def _repeats(first: float, repeats: int, budget: float = 0.5) -> int:
    """At least ``repeats`` calls (one if the warm-up took over a second), more while they fit in ``budget`` s."""
    if first > 1.0:
        return 1
    return int(min(max(repeats, budget / max(first, 1e-6)), 25))


def _timed(fn: Callable[[], Any]) -> tuple[float, float, Any]:
    """``(wall, cpu, fn())``: wall time (perf_counter) and process CPU time (process_time) of one call."""
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


def _median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, float, Any]:
    """Median wall and CPU time of ``fn`` over ``repeats`` calls after a warm-up call, and the last result."""
    first, _, _ = _timed(fn)  # warm-up (compiles CVXPY problems, fills caches)
    repeats = _repeats(first, repeats)
    walls, cpus, out = [], [], None
    for _ in range(max(1, repeats)):
        w, c, out = _timed(fn)
        walls.append(w)
        cpus.append(c)
    return statistics.median(walls), statistics.median(cpus), out


# ----------------------------------------------------------------------------- cases
def _cases(cfg: dict[str, Any], log: Callable[[str], None] | None) -> list[dict[str, Any]]:
    """``[{"case", "M", "structure", "group", "x"}]`` for every mu case of this size."""
    from robustgain.aolc import nominal_gain, performance_block, rate_block
    from robustgain.aolc.spec import load_spec
    from robustgain.errors import InputError

    cases: list[dict[str, Any]] = []
    ab = example_path("ab13md.npy")
    if ab.is_file():
        cases.append({"case": "AB13MD", "M": np.load(ab), "structure": BlockStructure.parse(_AB13MD_BLOCKS),
                      "group": "example"})
    examples: list[tuple[str, Path, float | None, float | None]] = [
        ("two-mass", example_path("two_mass.toml"), 0.9, math.sqrt(1.25))]
    if cfg["feedpump"]:
        examples.append(("feed-pump", example_path("feedpump.toml"), None, None))
    for name, path, eps, gamma in examples:
        if not path.is_file():
            if log:
                log(f"note: {path.name} not found; {name} cases skipped")
            continue
        spec = load_spec(path)
        g = spec.lft
        eps = eps or spec.eps
        gamma = gamma or math.sqrt(spec.ratio)
        A = nominal_gain(g.nominal)
        rb = rate_block(g, A)
        cases.append({"case": f"{name} rate", "M": rb.matrix(eps), "structure": rb.structure, "group": "example"})
        try:
            pb = performance_block(g, A)
            cases.append({"case": f"{name} performance", "M": pb.matrix(gamma), "structure": pb.structure,
                          "group": "example"})
        except InputError as exc:  # pragma: no cover - the shipped examples are regular
            if log:
                log(f"note: {name} performance block skipped ({exc})")
    rng = np.random.default_rng(20261213)
    for n in cfg["random"]:
        s = random_structure(n, rng)
        M = (rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))) / math.sqrt(2 * n)
        cases.append({"case": f"random {n}", "M": M, "structure": s, "group": "size", "x": n})
    rng = np.random.default_rng(7)
    for k in cfg["params"]:
        s = BlockStructure((*(Block("real", 1, 1) for _ in range(k)), Block("full", 2, 2)))
        n = k + 2
        M = (rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))) / math.sqrt(2 * n)
        cases.append({"case": f"{k} params", "M": M, "structure": s, "group": "params", "x": k})
    return cases


def _mu_rows(cases, cfg, solvers, log) -> list[dict[str, Any]]:
    from robustgain.mu import mu_upper_bound

    rows = []
    for c in cases:
        M, s = c["M"], c["structure"]
        size = s.delta_shape[0]
        for solver, ok in solvers.items():
            row: dict[str, Any] = {"case": c["case"], "group": c["group"], "structure": str(s), "size": size,
                                   "params": sum(1 for b in s if b.kind == "real"), "solver": solver}
            if c.get("x") is not None:
                row["x"] = c["x"]
            if not ok:
                row["status"] = "not installed"
            elif solver != "native" and size > cfg["conic_max"][solver]:
                row["status"] = f"skipped (size > {cfg['conic_max'][solver]} in this run)"
            elif solver != "native" and c["group"] == "params":
                row["status"] = "skipped (native only)"
            else:
                def call(solver=solver, M=M, s=s):
                    return mu_upper_bound(M, s, solver=solver)

                # wall and solver times: medians over the repeats (each the function's own timing);
                # CPU time: process_time around each call
                warm = call()
                reps = _repeats(warm.wall_time, cfg["repeats"] if solver == "native" else max(1, cfg["repeats"] // 2))
                timed = [_timed(call) for _ in range(reps)]
                res = [t[2] for t in timed]
                mid = sorted(res, key=lambda r: r.wall_time)[len(res) // 2]
                row.update({"status": mid.status, "wall_time": statistics.median(r.wall_time for r in res),
                            "cpu_time": statistics.median(t[1] for t in timed),
                            "solve_time": statistics.median(r.solve_time for r in res),
                            "solves": mid.solves, "bound": mid.value, "repeats": reps})
            rows.append(row)
            if log and "wall_time" in row:
                log(f"  {row['case']:<22} {solver:<9} {row['wall_time'] * 1e3:9.2f} ms wall "
                    f"{row['cpu_time'] * 1e3:9.2f} ms CPU  "
                    f"{row['solves']:3d} solves  bound {row['bound']:.10g}")
    return rows


def _interleaved(M: np.ndarray, s: BlockStructure, repeats: int) -> dict[str, float]:
    """Slycot and robustgain timed call by call in turn (same load for both).

    Returns Slycot's bound and the medians of wall and CPU time (process_time) per call of
    each: ``bound``, ``wall_time``, ``cpu_time`` (Slycot), ``ours_wall``, ``ours_cpu``. CPU
    time is what a preempted call does not accumulate while it waits, so a short call is
    not favoured over a long one on a loaded machine.
    """
    from robustgain.mu import mu_upper_bound

    first, _, v = _timed(lambda: slycot_mu_upper(M, s))
    mu_upper_bound(M, s)
    n = _repeats(first, max(5, repeats))
    ws, cs, wo, co = [], [], [], []
    for _ in range(n):
        w, c, _ = _timed(lambda: slycot_mu_upper(M, s))
        ws.append(w)
        cs.append(c)
        w, c, _ = _timed(lambda: mu_upper_bound(M, s))
        wo.append(w)
        co.append(c)
    med = statistics.median
    return {"bound": v, "wall_time": med(ws), "cpu_time": med(cs), "ours_wall": med(wo), "ours_cpu": med(co),
            "repeats": n}


def _peer_rows(cases, mu_rows, cfg, log) -> list[dict[str, Any]]:
    native = {r["case"]: r for r in mu_rows if r["solver"] == "native" and "wall_time" in r}
    try:
        import slycot  # noqa: F401

        have_slycot = True
    except ImportError:
        have_slycot = False
    rows = []
    for c in cases:
        s, M = c["structure"], c["M"]
        ours = native.get(c["case"])
        if ours is None:
            continue
        row: dict[str, Any] = {"case": c["case"], "bound": ours["bound"], "wall_time": ours["wall_time"],
                               "cpu_time": ours["cpu_time"]}
        if not have_slycot:
            row["slycot"] = {"status": "not installed"}
        elif not slycot_supports(s):
            row["slycot"] = {"status": "structure not supported"}
        else:
            it = _interleaved(M, s, cfg["repeats"])
            v = it["bound"]
            row["slycot"] = {"status": "ok", "wall_time": it["wall_time"], "cpu_time": it["cpu_time"], "bound": v,
                             "ours_interleaved": it["ours_wall"], "ours_interleaved_cpu": it["ours_cpu"],
                             "time_ratio": it["ours_cpu"] / it["cpu_time"] if it["cpu_time"] > 0 else float("nan"),
                             "wall_ratio": it["ours_wall"] / it["wall_time"],
                             "time_ratio_clock": "cpu", "repeats": it["repeats"],
                             "bound_rel_diff": (ours["bound"] - v) / v if v else float("nan")}
        if s.delta_shape[0] <= cfg["naive_max"] and (c["case"] == "AB13MD" or c["group"] != "params"):
            t, tc, (v, n) = _timed(lambda: naive_mu_upper(M, s))  # noqa: B023 (called at once)
            row["naive"] = {"status": "ok", "wall_time": t, "cpu_time": tc, "bound": v, "solves": n,
                            "speedup": tc / ours["cpu_time"] if ours["cpu_time"] > 0 else float("nan"),
                            "speedup_wall": t / ours["wall_time"], "speedup_clock": "cpu",
                            "bound_rel_diff": (ours["bound"] - v) / v}
        else:
            row["naive"] = {"status": f"skipped (size > {cfg['naive_max']})"}
        rows.append(row)
        if log:
            sl, nv = row["slycot"], row["naive"]
            nan = float("nan")
            log(f"  {c['case']:<22} slycot {sl.get('cpu_time', nan) * 1e3:8.2f} ms CPU "
                f"(CPU ratio {sl.get('time_ratio', nan):.2f}, wall ratio {sl.get('wall_ratio', nan):.2f})"
                f", naive {nv.get('cpu_time', nan):.2f} s CPU (speed-up {nv.get('speedup', nan):.0f}x)")
    return rows


def _synthesis_rows(cfg, log) -> list[dict[str, Any]]:
    from robustgain.aolc import synthesize
    from robustgain.aolc.spec import load_spec

    rows: list[dict[str, Any]] = []
    examples = [("two-mass", example_path("two_mass.toml"))]
    if cfg["feedpump"]:
        examples.append(("feed-pump", example_path("feedpump.toml")))
    for name, path in examples:
        if not path.is_file():
            rows.append({"example": name, "status": f"{path.name} not found"})
            continue
        spec = load_spec(path)
        reps = 1 if cfg is SIZES["smoke"] else 2
        def run(spec: Any = spec) -> Any:
            return synthesize(spec.lft, spec.eps, spec.ratio)

        first, first_cpu, _ = _timed(run)  # includes any one-off set-up in this process
        t, tc, res = _median_time(run, reps)
        rows.append({"example": name, "status": "ok", "wall_time": t, "cpu_time": tc, "first_call": first,
                     "first_call_cpu": first_cpu,
                     "spec_met": bool(res.spec_met),
                     "eps": spec.eps, "ratio": spec.ratio, "timings": dict(res.timings),
                     "certified_rate": res.certificate.convergence_rate,
                     "certified_ratio": res.certificate.performance_ratio})
        if log:
            log(f"  synthesis {name:<10} {t:7.3f} s wall, {tc:7.3f} s CPU "
                f"(D-K {res.timings['synthesis']:.3f} s, analyses "
                f"{res.timings['analysis']:.3f} s), spec met: {res.spec_met}")
    return rows


def _monte_carlo(cfg, log) -> dict[str, Any]:
    from robustgain.aolc import nominal_gain, simulate_adaptation
    from robustgain.aolc.spec import load_spec

    samples, cycles = cfg["mc"]
    spec = load_spec(example_path("two_mass.toml"))
    g = spec.lft
    rng = np.random.default_rng(0)
    deltas, T = g.sample(rng, samples)
    X0 = spec.uncontrolled_vibration(deltas)
    X0 = np.ones(g.shape[0]) if X0 is None else X0
    A = 0.6 * nominal_gain(g.nominal)
    t, tc, _ = _median_time(lambda: simulate_adaptation(T, A, X0, cycles=cycles), 3)
    out = {"example": "two-mass", "samples": samples, "cycles": cycles, "wall_time": t, "cpu_time": tc,
           "plant_cycles_per_s": samples * cycles / t}
    if log:
        log(f"  Monte Carlo {samples} x {cycles}: {t:.3f} s wall, {tc:.3f} s CPU "
            f"({out['plant_cycles_per_s']:.3g} plant-cycles/s)")
    return out


def _bounds_batch(seed: int, count: int = 8) -> float:
    """``count`` mu bounds of a random size-16 structure (a unit of work for the efficiency measurement)."""
    from robustgain.mu import mu_upper_bound

    set_blas_threads(1)
    rng = np.random.default_rng(seed)
    s = random_structure(16, rng)
    M = rng.standard_normal((16, 16)) + 1j * rng.standard_normal((16, 16))
    t0 = time.perf_counter()
    for _ in range(count):
        mu_upper_bound(M, s)
    return time.perf_counter() - t0


def _pool_efficiency(cfg) -> dict[str, Any]:
    """Two independent batches of mu bounds: serially versus a started 2-process pool."""
    one = _bounds_batch(1, 1)  # calibrate: each of the two units takes about parallel_work / 2 s
    count = max(1, round(0.5 * cfg["parallel_work"] / max(one, 1e-4)))
    seeds = (1, 2)
    t0 = time.perf_counter()
    for sd in seeds:
        _bounds_batch(sd, count)
    t1 = time.perf_counter() - t0
    ctx = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        list(pool.map(_bounds_batch, (0, 0), (1, 1)))  # start the workers (imports) before timing
        t0 = time.perf_counter()
        list(pool.map(_bounds_batch, seeds, (count, count)))
        t2 = time.perf_counter() - t0
    return {"method": f"2 independent batches of {count} mu bounds (size 16), started ProcessPoolExecutor vs serial",
            "t1": t1, "t2": t2, "efficiency": t1 / (2 * t2)}


def _parallel(cfg, log) -> dict[str, Any]:
    """Efficiency ``T1 / (2 T2)`` from 1 to 2 workers (a point schedule when available, and a bare pool)."""
    sched: Any
    try:
        from robustgain import schedule as sched
    except ImportError:
        sched = None
    # worker processes read OPENBLAS_NUM_THREADS when they start: one BLAS thread each, like this process
    saved = os.environ.get("OPENBLAS_NUM_THREADS")
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    try:
        pool = _pool_efficiency(cfg)
        if sched is not None and cfg["schedule"] and hasattr(sched, "run_point_schedule"):
            spec = example_path("two_mass.toml")
            speeds = sched.parse_speeds("1.0:1.75:0.05")
            times = {}
            for workers in (1, 2):
                with tempfile.TemporaryDirectory() as folder:
                    t0 = time.perf_counter()
                    sched.run_point_schedule(spec, speeds, folder, workers=workers, chain=4, show_progress=False)
                    times[workers] = time.perf_counter() - t0
            out: dict[str, Any] = {"method": f"point schedule, two-mass, {len(speeds)} speeds in chains of 4 "
                   "(2 workers: includes starting the processes)",
                   "t1": times[1], "t2": times[2], "efficiency": times[1] / (2 * times[2]), "pool": pool}
        else:
            out = {**pool, "pool": pool}
    finally:
        if saved is None:
            os.environ.pop("OPENBLAS_NUM_THREADS", None)
        else:
            os.environ["OPENBLAS_NUM_THREADS"] = saved
    if log:
        log(f"  parallel: 1 worker {out['t1']:.2f} s, 2 workers {out['t2']:.2f} s, efficiency "
            f"{out['efficiency']:.2f} ({out['method']}); bare pool {pool['efficiency']:.2f}")
    return out


def _scaling(mu_rows) -> dict[str, Any]:
    out = {}
    for group, label in (("size", "total block size"), ("params", "uncertain parameters")):
        rows = sorted((r for r in mu_rows if r["group"] == group and r["solver"] == "native" and "wall_time" in r),
                      key=lambda r: r["x"])
        xs = [r["x"] for r in rows]
        ts = [r["wall_time"] for r in rows]
        out[group] = {"label": label, "x": xs, "wall_time": ts, "solves": [r["solves"] for r in rows],
                      "exponent": fit_exponent(xs, ts),
                      "exponent_per_solve": fit_exponent(xs, [t / max(r["solves"], 1) for t, r in zip(ts, rows)])}
    return out


def _targets(res: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    ab = next((p for p in res["peers"] if p["case"] == "AB13MD"), None)
    if ab is not None and ab["slycot"].get("status") == "ok":
        sl = ab["slycot"]
        out.append({"target": "AB13MD no slower than Slycot ab13md (CPU time)",
                    "value": f"CPU time ratio {sl['time_ratio']:.2f} (wall {sl['wall_ratio']:.2f})",
                    "met": sl["time_ratio"] <= 1.0})
        out.append({"target": "AB13MD bound equal to Slycot's to 1e-6 relative",
                    "value": f"{sl['bound_rel_diff']:.2e}", "met": abs(sl["bound_rel_diff"]) <= 1e-6})
    nat = [r for r in res["mu"] if r["solver"] == "native" and "wall_time" in r and r["solve_time"] > 0]
    if nat:
        worst = max(nat, key=lambda r: r["wall_time"] / r["solve_time"])
        out.append({"target": "wall time per bound <= 2x solver time",
                    "value": f"worst {worst['wall_time'] / worst['solve_time']:.2f} ({worst['case']})",
                    "met": worst["wall_time"] <= 2 * worst["solve_time"]})
    for row, limit in zip(res["synthesis"], (0.5, 10.0)):
        if row.get("status") == "ok":
            out.append({"target": f"{row['example']} synthesis to spec < {limit:g} s",
                        "value": f"{row['wall_time']:.3f} s", "met": row["spec_met"] and row["wall_time"] < limit})
    mc = res["monte_carlo"]
    out.append({"target": f"Monte Carlo {mc['samples']} x {mc['cycles']} < 1 s", "value": f"{mc['wall_time']:.3f} s",
                "met": mc["wall_time"] < 1.0})
    return out


# ----------------------------------------------------------------------------- public
def run_bench(size: str = "full", *, log: Callable[[str], None] | None = print,
              blas_threads: int | None = 1) -> dict[str, Any]:
    """Run the benchmark; returns a JSON-able dict (see the module notes for the fields).

    Parameters
    ----------
    size : {"full", "quick", "smoke"}
        ``quick`` stays under a minute on a 2-core machine; ``smoke`` is for tests.
    log : callable, optional
        Receives one line per measurement as it is made.
    blas_threads : int or None
        Threads of every loaded OpenBLAS during the run (restored afterwards); ``None``
        leaves them as they are. See :func:`set_blas_threads`.

    Returns
    -------
    dict
        ``machine``, ``solvers``, ``mu`` (one row per case and solver), ``peers``,
        ``scaling``, ``synthesis``, ``monte_carlo``, ``parallel``, ``targets``, ``wall_time``.
    """
    from robustgain.errors import InputError

    if size not in SIZES:
        raise InputError(f"bench size: expected one of {', '.join(SIZES)}, got {size!r}")
    try:
        import slycot  # noqa: F401  (load its OpenBLAS copy too, so that its threads are set as well)
    except ImportError:
        pass
    from threadpoolctl import threadpool_limits

    before = set_blas_threads(None)
    with threadpool_limits(limits=blas_threads, user_api="blas"):  # restored on exit
        res = _run(SIZES[size], size, log)
    res["machine"]["blas_threads"] = {"requested": blas_threads, "before": before}
    return res


def _run(cfg: dict[str, Any], size: str, log: Callable[[str], None] | None) -> dict[str, Any]:
    import cvxpy
    import scipy

    t0, c0 = time.perf_counter(), time.process_time()
    solvers = installed_solvers()
    res: dict[str, Any] = {
        "size": size,
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                    "numpy": np.__version__, "scipy": scipy.__version__, "cvxpy": cvxpy.__version__,
                    "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None},
        "solvers": {k: ("installed" if v else "not installed") for k, v in solvers.items()},
        "clocks": {"wall_time": "time.perf_counter", "cpu_time": "time.process_time (all threads of the process)",
                   "ratios": "cpu_time (ours / Slycot, naive / ours); wall ratios beside them"},
    }
    try:
        import slycot

        res["solvers"]["slycot"] = f"installed ({getattr(slycot, '__version__', '?')})"
    except ImportError:
        res["solvers"]["slycot"] = "not installed"
    if log:
        log("mu upper bound (median wall and CPU time per call after a warm-up):")
    cases = _cases(cfg, log)
    res["mu"] = _mu_rows(cases, cfg, solvers, log)
    if log:
        log("peers:")
    res["peers"] = _peer_rows(cases, res["mu"], cfg, log)
    res["scaling"] = _scaling(res["mu"])
    if log:
        log("synthesis, Monte Carlo, parallel:")
    res["synthesis"] = _synthesis_rows(cfg, log)
    res["monte_carlo"] = _monte_carlo(cfg, log)
    res["parallel"] = _parallel(cfg, log)
    res["targets"] = _targets(res)
    res["wall_time"] = time.perf_counter() - t0
    res["cpu_time"] = time.process_time() - c0
    return res


def _ms(x: Any) -> str:
    return f"{x * 1e3:.2f}" if isinstance(x, float) and math.isfinite(x) else "-"


def format_table(res: dict[str, Any]) -> str:
    """The benchmark as plain-text (Markdown-compatible) tables.

    Parameters
    ----------
    res : dict
        A result of :func:`run_bench`.

    Returns
    -------
    str
    """
    lines = [f"robustgain bench ({res['size']}): {res['machine']['cpus']} CPUs, {res['machine']['platform']}, "
             f"load {', '.join(f'{v:.1f}' for v in res['machine']['load_average'] or [])}", ""]
    lines += ["| case | structure | solver | wall ms | CPU ms | solves | solver ms | bound |",
              "|---|---|---|---:|---:|---:|---:|---:|"]
    for r in res["mu"]:
        if "wall_time" in r:
            lines.append(f"| {r['case']} | {r['structure']} | {r['solver']} | {_ms(r['wall_time'])} | "
                         f"{_ms(r['cpu_time'])} | {r['solves']} | {_ms(r['solve_time'])} | {r['bound']:.10g} |")
        elif r["group"] != "params" or r["solver"] == "native":
            lines.append(f"| {r['case']} | {r['structure']} | {r['solver']} | {r['status']} | | | | |")
    lines += ["", "ours and Slycot timed call by call in turn; ratios and speed-ups use CPU time (process_time), "
              "wall times beside them; speed-up = naive CPU time / our CPU time", "",
              "| case | ours CPU ms | Slycot CPU ms | CPU ratio (ours/Slycot) | ours wall ms | Slycot wall ms | "
              "wall ratio | bound diff (rel) | naive CPU s | naive wall s | speed-up |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for p in res["peers"]:
        sl, nv = p["slycot"], p["naive"]
        sl_s = (f"{_ms(sl['ours_interleaved_cpu'])} | {_ms(sl['cpu_time'])} | {sl['time_ratio']:.2f} | "
                f"{_ms(sl['ours_interleaved'])} | {_ms(sl['wall_time'])} | {sl['wall_ratio']:.2f} | "
                f"{sl['bound_rel_diff']:.1e}"
                if sl.get("status") == "ok"
                else f"{_ms(p['cpu_time'])} | {sl['status']} | | {_ms(p['wall_time'])} | | |")
        nv_s = (f"{nv['cpu_time']:.2f} | {nv['wall_time']:.2f} | {nv['speedup']:.0f}x" if nv.get("status") == "ok"
                else f"{nv['status']} | | |")
        lines.append(f"| {p['case']} | {sl_s} | {nv_s} |")
    sc = res["scaling"]
    lines += ["", "Scaling (native solver): " + "; ".join(
        f"time ~ {v['label']}^{v['exponent']:.2f} (per solve ^{v['exponent_per_solve']:.2f})" for v in sc.values())]
    lines += ["", "| synthesis | wall s | CPU s | first call s | D-K s | analyses s | spec met | certified rate | "
              "certified ratio |",
              "|---|---:|---:|---:|---:|---:|---|---:|---:|"]
    for r in res["synthesis"]:
        if r.get("status") == "ok":
            lines.append(f"| {r['example']} | {r['wall_time']:.3f} | {r['cpu_time']:.3f} | {r['first_call']:.3f} | "
                         f"{r['timings']['synthesis']:.3f} | "
                         f"{r['timings']['analysis']:.3f} | {r['spec_met']} | {r['certified_rate']:.4g} | "
                         f"{r['certified_ratio']:.4g} |")
        else:
            lines.append(f"| {r['example']} | {r['status']} | | | | | | | |")
    mc, par = res["monte_carlo"], res["parallel"]
    lines += ["", f"Monte Carlo ({mc['example']}): {mc['samples']} plants x {mc['cycles']} cycles in "
              f"{mc['wall_time']:.3f} s wall ({mc['cpu_time']:.3f} s CPU) = {mc['plant_cycles_per_s']:.3g} "
              "plant-cycles/s (wall)",
              f"Parallel efficiency 1 -> 2 workers: {par['efficiency']:.2f} (1 worker {par['t1']:.2f} s, "
              f"2 workers {par['t2']:.2f} s; {par['method']})",
              f"Parallel efficiency of a bare pool: {par['pool']['efficiency']:.2f} "
              f"(1 worker {par['pool']['t1']:.2f} s, "
              f"2 workers {par['pool']['t2']:.2f} s; {par['pool']['method']})",
              "", "| target | measured | met |", "|---|---|---|"]
    lines += [f"| {t['target']} | {t['value']} | {'yes' if t['met'] else 'no'} |" for t in res["targets"]]
    lines += ["", f"total bench time {res['wall_time']:.1f} s wall, {res['cpu_time']:.1f} s CPU"]
    return "\n".join(lines)


def plot_scaling(res: dict[str, Any], path: str | Path) -> None:
    """Log-log plot of wall time per bound against block size and number of parameters.

    Parameters
    ----------
    res : dict
        A result of :func:`run_bench`.
    path : str or Path
        ``.png``, ``.pdf`` or ``.svg``; written atomically.

    Raises
    ------
    InputError
        For another file suffix.
    """
    import matplotlib.ticker
    from matplotlib.figure import Figure

    from robustgain.errors import InputError
    from robustgain.files import atomic_write

    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in {"png", "pdf", "svg"}:
        raise InputError(f"--plot {path}: expected a .png, .pdf or .svg file name")
    fig = Figure(figsize=(10, 4))  # no pyplot: no backend switch, no figure left open
    axes = fig.subplots(1, 2)
    for ax, (group, v) in zip(axes, res["scaling"].items()):
        ax.loglog(v["x"], v["wall_time"], "o-", label=f"robustgain (native), slope {v['exponent']:.2f}")
        peers = {p["case"]: p for p in res["peers"]}
        rows = [r for r in res["mu"] if r["group"] == group and r["solver"] == "native" and "wall_time" in r]
        sx = [r["x"] for r in rows if peers.get(r["case"], {}).get("slycot", {}).get("status") == "ok"]
        st = [peers[r["case"]]["slycot"]["wall_time"] for r in rows
              if peers.get(r["case"], {}).get("slycot", {}).get("status") == "ok"]
        if sx:
            ax.loglog(sx, st, "s--", label=f"Slycot ab13md, slope {fit_exponent(sx, st):.2f}")
        for solver, marker in (("CLARABEL", "^:"), ("SCS", "v:")):
            cr = [r for r in res["mu"] if r["group"] == group and r["solver"] == solver and "wall_time" in r]
            if len(cr) > 1:
                ax.loglog([r["x"] for r in cr], [r["wall_time"] for r in cr], marker, label=f"CVXPY + {solver}")
        ax.set_xticks(v["x"])
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(v["label"])
        ax.set_ylabel("wall time per mu upper bound, s")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"robustgain bench ({res['size']}), {res['machine']['cpus']} CPUs")
    atomic_write(path, lambda tmp: fig.savefig(tmp, format=suffix, dpi=120, bbox_inches="tight"))
