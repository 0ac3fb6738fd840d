"""robustgain: robust gain synthesis for rotor unbalance control.

Layers (imports go one way, down this list):

``errors``, ``specfile``, ``files``, ``progress``
    utilities used everywhere
``uncertainty``
    value objects: parameters, blocks, block structures
``mu``
    certified structured-singular-value bounds
``plants``
    lumped and beam rotor models, example factories
``lft``
    LFT object, ``F_u`` / ``F_l``, Redheffer star product, builders, sampling
    (after ``mu``: well-posedness on the whole box is a mu bound); ``speedband``: speed-band
    models of large rotors (a reduced speed block plus a certified error block)
``verify``
    the Monte-Carlo harness shared by the controller families
``aolc``, ``aac``, ``fslq``
    the three controller families
``schedule``, ``bench``
    gain schedules over speed, benchmarks
``plots``, ``cli``
    presentation
"""

from __future__ import annotations

__version__ = "0.1.0"

from robustgain.aolc import analyze, load_spec, nominal_gain, synthesize
from robustgain.errors import (
    IllPosedLFTError,
    InfeasibleSpecError,
    InputError,
    ParameterError,
    RobustGainError,
    SolverError,
    SpecError,
    StructureError,
)
from robustgain.lft import (
    UncertainLFT,
    dynamic_stiffness_lft,
    influence_lft,
    lower_lft,
    speed_band_lft,
    star_product,
    state_space_lft,
    upper_lft,
)
from robustgain.mu import mu_bounds, mu_lower_bound, mu_upper_bound
from robustgain.plants import StructuralModel, UncertainTerm, feedpump_example, two_mass_example
from robustgain.speedband import SpeedBandModel, reduced_speed_band_lft, speed_band_model
from robustgain.uncertainty import Block, BlockStructure, ComplexParameter, RealParameter
from robustgain.verify import monte_carlo

__all__ = [
    "Block",
    "BlockStructure",
    "ComplexParameter",
    "IllPosedLFTError",
    "InfeasibleSpecError",
    "InputError",
    "ParameterError",
    "RealParameter",
    "RobustGainError",
    "SolverError",
    "SpecError",
    "SpeedBandModel",
    "StructuralModel",
    "StructureError",
    "UncertainLFT",
    "UncertainTerm",
    "__version__",
    "analyze",
    "dynamic_stiffness_lft",
    "feedpump_example",
    "influence_lft",
    "load_spec",
    "lower_lft",
    "monte_carlo",
    "mu_bounds",
    "mu_lower_bound",
    "mu_upper_bound",
    "nominal_gain",
    "reduced_speed_band_lft",
    "speed_band_lft",
    "speed_band_model",
    "star_product",
    "state_space_lft",
    "synthesize",
    "two_mass_example",
    "upper_lft",
]
