"""Build the ROSS rotor of examples/ross_amb.toml and save it as examples/ross_amb_rotor.toml.

A 1 m steel shaft (50 mm, 20 Timoshenko elements with shear, rotary inertia and
gyroscopic terms), three disks and two magnetic bearings (ROSS
``MagneticBearingElement``, PD control: stiffness and damping depend on the
frequency through the controller's derivative filter; tabulated over 200..1600 rad/s).
Its second pair of whirl modes (conical) crosses the 1x line at 6 060 and 6 288 rpm, inside the operating
range 4 000-12 000 rpm of the spec.

Run from the repository root (needs ``pip install robustgain[ross]``)::

    python examples/ross_amb_rotor.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from robustgain.plants.ross import import_ross

HERE = Path(__file__).resolve().parent


def build_rotor():
    """The rotor (a ``ross.Rotor``)."""
    rs = import_ross()
    steel = rs.Material(name="steel_rg", rho=7850.0, E=2.05e11, Poisson=0.29)
    shaft = [rs.ShaftElement(L=0.05, idl=0.0, odl=0.05, material=steel, shear_effects=True,
                             rotary_inertia=True, gyroscopic=True) for _ in range(20)]
    disks = [rs.DiskElement.from_geometry(n=n, material=steel, width=0.03, i_d=0.05, o_d=od)
             for n, od in ((3, 0.28), (10, 0.20), (17, 0.28))]
    freq = list(np.linspace(200.0, 1600.0, 29))
    ambs = [rs.MagneticBearingElement(n=n, g0=0.8e-3, i0=2.0, ag=1e-3, nw=400, alpha=0.392, k_amp=1.0,
                                      k_sense=4000.0, kp_pid=3.0, kd_pid=0.0008, ki_pid=0.0, frequency=freq,
                                      tag=tag)
            for n, tag in ((1, "amb_de"), (19, "amb_nde"))]
    return rs.Rotor(shaft, disks, ambs)


def main(out: str | Path = HERE / "ross_amb_rotor.toml") -> Path:
    rotor = build_rotor()
    rotor.save(Path(out))
    return Path(out)


if __name__ == "__main__":
    print(f"wrote {main(*sys.argv[1:])}")
