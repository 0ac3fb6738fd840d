"""Spec files (TOML) of convergent-control problems.

A spec names the plant, the operating speed, the uncertain parameters and the
design targets. Four plant kinds are accepted (full reference: ``docs/spec.md``):

``lumped``
    masses, springs and dampers between degrees of freedom (``0`` is ground);
``beam``
    a planar finite-element beam rotor (:func:`robustgain.plants.beam.beam_rotor_from_table`),
    inline as ``[plant.rotor]`` or from ``rotor_file``;
``state_space``
    ``A, B, C, D`` at the nominal parameters plus per-parameter changes;
``influence``
    measured ``T_hat`` with per-element complex error discs or a full-block error.

Every bad value is refused with one line naming the field (:class:`SpecError`).

Examples
--------
>>> spec = load_spec("examples/two_mass.toml")   # from the repository root
>>> str(spec.lft.structure), spec.lft.shape, spec.eps, spec.ratio
('r1', (2, 1), 0.9, 1.25)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robustgain.errors import IllPosedLFTError, InputError, SpecError
from robustgain.lft import UncertainLFT, dynamic_stiffness_lft, influence_lft, state_space_lft
from robustgain.plants.beam import beam_rotor_from_table
from robustgain.plants.structural import StructuralModel, UncertainTerm
from robustgain.specfile import Table, load_toml
from robustgain.speedband import SpeedBandModel, reduced_speed_band_lft, speed_band_model
from robustgain.uncertainty import UNITS, RealParameter

__all__ = ["ConvergentSpec", "load_spec", "spec_from_table"]


@dataclass(frozen=True)
class ConvergentSpec:
    """A parsed convergent-control problem.

    Attributes
    ----------
    name : str
    lft : UncertainLFT
        Uncertain influence coefficients at the operating speed (the design model).
    speed : float
        Operating speed, rad/s.
    eps : float
        Target convergence rate in (0, 1).
    ratio : float
        Target ``J_n / J_opt`` (>= 1).
    alpha : float or None
        Seed's finite alpha (``None``: exact alpha = infinity form).
    unbalance_lft : UncertainLFT or None
        Influence of the unbalance forcing on the sensors (``X0`` per plant), when given.
    model : StructuralModel or None
        The structural model (lumped and beam plants).
    source : dict
        The spec as read (echoed in results).
    """

    name: str
    lft: UncertainLFT
    speed: float
    eps: float
    ratio: float
    alpha: float | None
    unbalance_lft: UncertainLFT | None
    model: StructuralModel | None
    source: dict[str, Any]
    path: str | None = None
    _unbalance_input: np.ndarray | None = None

    def uncontrolled_vibration(self, deltas: np.ndarray | None = None) -> np.ndarray | None:
        """``X0`` of the unbalance at the nominal plant (or for a stack of ``Delta``)."""
        if self.unbalance_lft is None:
            return None
        if deltas is None:
            return self.unbalance_lft.nominal[:, 0]
        return self.unbalance_lft.upper(deltas)[..., 0]

    def lft_at(self, speed: float) -> UncertainLFT:
        """The design LFT at another speed (rad/s); needs a structural model (lumped or beam plant)."""
        if self.model is None:
            raise InputError(f"{self.name}: only lumped and beam plants can be re-evaluated at another speed")
        return dynamic_stiffness_lft(self.model, float(speed))

    def band_model(self, low: float, high: float, *, order: int | None = None) -> SpeedBandModel:
        """The design model over the speed band ``[low, high]`` (rad/s), speed as a real parameter.

        Exact (:func:`robustgain.lft.speed_band_lft`) when the speed block ``2 n_dof`` is at
        most :data:`robustgain.speedband.EXACT_BAND_MAX` and ``order`` is not given;
        otherwise reduced to ``order`` kept poles with a certified error block
        (:func:`robustgain.speedband.reduced_speed_band_lft`).
        """
        if self.model is None:
            raise InputError(f"{self.name}: only lumped and beam plants support speed bands")
        if order is not None:
            return reduced_speed_band_lft(self.model, low, high, order=order)
        return speed_band_model(self.model, low, high)

    def band_lft(self, low: float, high: float, *, order: int | None = None) -> UncertainLFT:
        """The LFT of :meth:`band_model`."""
        return self.band_model(low, high, order=order).lft

    def at_speed(self, speed: float) -> ConvergentSpec:
        """A copy of the spec at another operating speed (rad/s)."""
        unb = None
        if self.unbalance_lft is not None and self.model is not None:
            aug = self.model.with_inputs(np.hstack([self.model.inputs, self._unbalance_input]))
            unb = dynamic_stiffness_lft(aug, float(speed), check=False).select_inputs(
                slice(self.model.n_inputs, self.model.n_inputs + 1))
        return ConvergentSpec(self.name, self.lft_at(speed), float(speed), self.eps, self.ratio, self.alpha, unb,
                              self.model, self.source, self.path, self._unbalance_input)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "path": self.path, "speed_rad_s": self.speed,
                "targets": {"convergence_rate": self.eps, "performance_ratio": self.ratio,
                            "alpha": "inf" if self.alpha is None else self.alpha},
                "structure": str(self.lft.structure), "spec": self.source}


# ----------------------------------------------------------------------------- pieces
def _speed(t: Table) -> float:
    with t:
        unit = t.choice("unit", ("rad/s", "rpm", "Hz"), "rad/s")
        return t.number("speed", positive=True) * UNITS[unit]


def _parameters(root: Table) -> tuple[dict[str, RealParameter], dict[str, str]]:
    """The ``[uncertain.NAME]`` parameters and the unit each was written in (``""``: SI)."""
    tabs = root.tables("uncertain", {})
    return ({name: RealParameter.from_table(name, tab) for name, tab in tabs.items()},
            {name: tab.data.get("unit", "") for name, tab in tabs.items()})


#: units a lumped spring or damper parameter may be written in ("" = SI)
_LUMPED_UNITS = {"k": ("", "N/m", "N/mm", "N/um"), "c": ("", "N s/m", "N s/mm")}


def _value(t: Table, key: str, params: dict[str, RealParameter], units: dict[str, str], used: set[str]):
    """A number or the name of an uncertain parameter written in a unit of ``key`` (spring or damper)."""
    v = t.raw(key)
    if isinstance(v, str):
        if v not in params:
            raise t.error(key, f"parameter {v!r} is referenced but not defined in [uncertain]")
        if units[v] not in _LUMPED_UNITS[key]:
            raise t.error(key, f"[uncertain.{v}] is written in {units[v]!r}, not a unit of "
                          f"{'stiffness' if key == 'k' else 'damping'} (expected "
                          f"{', '.join(u for u in _LUMPED_UNITS[key] if u)})")
        if key == "c" and params[v].lo < 0:  # allow_sign_change does not make a passive damper active
            raise t.error(key, f"[uncertain.{v}] goes down to {params[v].lo:g} N s/m: a damper must stay >= 0 "
                          "over its range (narrow the range)")
        used.add(v)
        return params[v]
    return t.number(key, nonnegative=True)


def _dof(t: Table, key: str, n: int, allow_ground: bool = False) -> int:
    v = t.raw(key)
    lo = 0 if allow_ground else 1
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= n:
        raise t.error(key, f"degree of freedom {v!r} does not exist (expected {lo}..{n})")
    return v


def _dofs(t: Table, key: str, n: int) -> list[int]:
    v = t.raw(key)
    if not isinstance(v, list) or not v:
        raise t.error(key, f"expected a non-empty list of degrees of freedom 1..{n}")
    for x in v:
        if isinstance(x, bool) or not isinstance(x, int) or not 1 <= x <= n:
            raise t.error(key, f"degree of freedom {x!r} does not exist (expected 1..{n})")
    return list(v)


def _lumped(plant: Table, params: dict[str, RealParameter],
            units: dict[str, str]) -> tuple[StructuralModel, np.ndarray | None]:
    used: set[str] = set()
    masses = plant.numbers("masses")
    n = len(masses)
    if n == 0 or any(m <= 0 for m in masses):
        raise plant.error("masses", "expected a list of masses > 0 (kg), one per degree of freedom")
    M = np.diag(masses)
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    terms: list[UncertainTerm] = []
    for kind, key, matrix in (("springs", "k", "stiffness"), ("dampers", "c", "damping")):
        raw = plant.raw(kind, [])
        if not isinstance(raw, list):
            raise plant.error(kind, "expected an array of tables")
        for i, item in enumerate(raw):
            t = Table(item, f"{plant.path}.{kind}[{i}]", plant.source)
            with t:
                between = t.raw("between")
                if not (isinstance(between, list) and len(between) == 2):
                    raise t.error("between", "expected [i, j] (degrees of freedom; 0 = ground)")
                ij = []
                for x in between:
                    if isinstance(x, bool) or not isinstance(x, int) or not 0 <= x <= n:
                        raise t.error("between", f"degree of freedom {x!r} does not exist (expected 0..{n})")
                    ij.append(x)
                if ij[0] == ij[1]:
                    raise t.error("between", "the two ends must differ")
                d = np.zeros((n, n))
                for a in ij:
                    if a:
                        d[a - 1, a - 1] += 1.0
                if ij[0] and ij[1]:
                    d[ij[0] - 1, ij[1] - 1] -= 1.0
                    d[ij[1] - 1, ij[0] - 1] -= 1.0
                val = _value(t, key, params, units, used)
                if isinstance(val, RealParameter):
                    terms.append(UncertainTerm(val, matrix, d))
                elif matrix == "stiffness":
                    K += val * d
                else:
                    C += val * d
    act = _dofs(plant, "actuators", n)
    sens = _dofs(plant, "sensors", n)
    unb = plant.raw("unbalance", None)
    b_u = None
    if unb is not None:
        if not isinstance(unb, list) or not unb:
            raise plant.error("unbalance", "expected a list of degrees of freedom carrying a unit force")
        b_u = np.zeros((n, 1))
        for x in unb:
            if isinstance(x, bool) or not isinstance(x, int) or not 1 <= x <= n:
                raise plant.error("unbalance", f"degree of freedom {x!r} does not exist (expected 1..{n})")
            b_u[x - 1, 0] += 1.0
    for name in params:
        if name not in used:
            raise SpecError(f"{plant.source + ': ' if plant.source else ''}[uncertain.{name}] is never used "
                            "by the plant")
    B = np.zeros((n, len(act)))
    for c, a in enumerate(act):
        B[a - 1, c] = 1.0
    Cout = np.zeros((len(sens), n))
    for r, s in enumerate(sens):
        Cout[r, s - 1] = 1.0
    model = StructuralModel(M, C, K, B, Cout, tuple(terms),
                            input_names=tuple(f"F@{a}" for a in act),
                            output_names=tuple(f"x{s}" for s in sens))
    return model, b_u


def _beam(plant: Table, root: Table) -> tuple[StructuralModel, np.ndarray | None]:
    if "rotor" in plant and "rotor_file" in plant:
        raise plant.error(None, "give either [plant.rotor] or rotor_file, not both")
    if "rotor_file" in plant:
        rel = plant.string("rotor_file")
        base = Path(plant.source).parent if plant.source else Path(".")
        path = (base / rel) if not Path(rel).is_absolute() else Path(rel)
        if not path.is_file():
            raise plant.error("rotor_file", f"{path}: file not found")
        rotor_table = load_toml(path)
    else:
        rotor_table = plant.table("rotor")
    rotor = beam_rotor_from_table(rotor_table)
    model = rotor.structural_model()
    unb = plant.raw("unbalance_nodes", None)
    b_u = None
    if unb is not None:
        nodes = len(rotor.elements) + 1
        if not isinstance(unb, list) or not unb:
            raise plant.error("unbalance_nodes", "expected a list of node numbers")
        b_u = np.zeros((model.n_dof, 1))
        for x in unb:
            if isinstance(x, bool) or not isinstance(x, int) or not 0 <= x < nodes:
                raise plant.error("unbalance_nodes", f"node {x!r} does not exist (rotor has nodes 0..{nodes - 1})")
            b_u[2 * x, 0] += 1.0
    return model, b_u


def _state_space(plant: Table, params: dict[str, RealParameter], speed: float) -> UncertainLFT:
    A = plant.matrix("A")
    n = A.shape[0]
    if A.shape != (n, n):
        raise plant.error("A", f"expected a square matrix, got shape {A.shape}")
    B = plant.matrix("B", shape=(n, None))
    C = plant.matrix("C", shape=(None, n))
    D = plant.matrix("D", np.zeros((C.shape[0], B.shape[1])), shape=(C.shape[0], B.shape[1]))
    terms_t = plant.tables("terms", {})
    terms = []
    for name, tt in terms_t.items():
        if name not in params:
            raise tt.error(None, f"parameter {name!r} is referenced but not defined in [uncertain]")
        with tt:
            shapes = {"A": (n, n), "B": B.shape, "C": C.shape, "D": D.shape}
            mats = {k: tt.matrix(k, shape=shapes[k]) for k in "ABCD" if k in tt}
        terms.append((params[name], mats))
    for name in params:
        if name not in terms_t:
            raise plant.error("terms", f"[uncertain.{name}] has no [plant.terms.{name}] entry")
    return state_space_lft((np.real_if_close(A), np.real_if_close(B), np.real_if_close(C), np.real_if_close(D)),
                           terms, speed)


def _influence(plant: Table) -> UncertainLFT:
    T_hat = plant.matrix("T_hat")
    n, m = T_hat.shape
    if "element_radius" in plant and "full_block" in plant:
        raise plant.error(None, "give either element_radius or full_block, not both")
    if "element_radius" in plant:
        v = plant.raw("element_radius")
        R = np.full((n, m), float(v)) if isinstance(v, int | float) and not isinstance(v, bool) else (
            plant.matrix("element_radius", shape=(n, m)).real)
        if not np.all(np.isfinite(R)) or np.any(R < 0):
            raise plant.error("element_radius", "expected finite radii >= 0")
        return influence_lft(T_hat, element_radius=R)
    fb = plant.table("full_block")
    with fb:
        kind = fb.choice("kind", ("input", "output", "additive"))
        if kind == "additive":
            W1 = fb.matrix("left", np.eye(n), shape=(n, None))
            W2 = fb.matrix("right", np.eye(m), shape=(None, m))
            return influence_lft(T_hat, full_block={"kind": kind, "left": W1, "right": W2})
        w = fb.number("weight", nonnegative=True)
    return influence_lft(T_hat, full_block={"kind": kind, "weight": w})


def spec_from_table(root: Table, path: str | None = None) -> ConvergentSpec:
    """Build a :class:`ConvergentSpec` from a root table (see :func:`load_spec`)."""
    with root:
        name = root.string("name", Path(path).stem if path else "spec")
        speed = _speed(root.table("operating"))
        targets = root.table("targets")
        with targets:
            eps = targets.number("convergence_rate", lo=0.0, hi=1.0, open_lo=True, open_hi=True)
            ratio = targets.number("performance_ratio", lo=1.0)
            alpha_raw = targets.raw("alpha", "inf")
            if alpha_raw in ("inf", "infinity"):
                alpha = None
            else:
                alpha = targets.number("alpha", positive=True)
        plant = root.table("plant")
        with plant:
            kind = plant.choice("kind", ("lumped", "beam", "state_space", "influence"))
            model = b_u = None
            if kind in ("lumped", "state_space"):  # elsewhere [uncertain] is an unknown key, not ignored
                params, units = _parameters(root)
            if kind == "lumped":
                model, b_u = _lumped(plant, params, units)
            elif kind == "beam":
                model, b_u = _beam(plant, root)
            elif kind == "state_space":
                lft = _state_space(plant, params, speed)
            else:
                lft = _influence(plant)
        prefix = f"{path}: " if path else ""
        where = f"{prefix}plant at {speed:g} rad/s"
        try:
            if model is not None:
                lft = dynamic_stiffness_lft(model, speed)
                unb = None
                if b_u is not None:
                    aug = model.with_inputs(np.hstack([model.inputs, b_u]))
                    full = dynamic_stiffness_lft(aug, speed, check=False)
                    unb = full.select_inputs(slice(model.n_inputs, model.n_inputs + 1))
            else:
                unb = None
        except IllPosedLFTError as exc:  # its message already names the speed
            raise IllPosedLFTError(f"{prefix}{exc}") from None
        except ArithmeticError:  # e.g. Omega^2 overflows: the numbers are not in SI units
            raise SpecError(f"{where}: the dynamic stiffness overflows floating point; check the units "
                            "of [operating] speed, masses and stiffnesses") from None
        n, m = lft.shape
        if n < m:
            raise SpecError(f"{path + ': ' if path else ''}[plant] needs at least as many sensors ({n}) "
                            f"as actuators ({m})")
        T_hat = lft.nominal
        if np.linalg.matrix_rank(T_hat) < m or np.linalg.cond(T_hat) > 1e12:
            raise SpecError(f"{where}: the nominal influence matrix is rank deficient; "
                            "check actuator and sensor locations")
    return ConvergentSpec(name, lft, speed, eps, ratio, alpha, unb, model, root.data, path, b_u)


def load_spec(path: str | Path) -> ConvergentSpec:
    """Read a convergent-control spec file.

    Raises
    ------
    SpecError, IllPosedLFTError
        One line naming the field and the expected form.
    """
    try:
        return spec_from_table(load_toml(path), str(path))
    except InputError:
        raise
    except (ValueError, TypeError) as exc:  # pragma: no cover - last-resort guard: still one line
        raise SpecError(f"{path}: {exc}") from None


