"""Plant models: structural (mass-spring-damper, beam, matrices, ROSS) rotor models and paper example factories."""

from robustgain.plants.beam import (
    STEEL,
    BeamRotor,
    Bearing,
    Disk,
    ShaftElement,
    beam_rotor_from_table,
    element_matrices,
    load_beam_rotor,
    uniform_shaft,
)
from robustgain.plants.feedpump import (
    FEEDPUMP_DELTAS,
    FEEDPUMP_DELTAS_NORMALISED,
    FeedPumpGeometry,
    feedpump_example,
    feedpump_geometry,
    feedpump_parameters,
    feedpump_rotor,
    feedpump_speed_rpm,
)
from robustgain.plants.ross import from_ross
from robustgain.plants.structural import (
    Deviation,
    SpeedTable,
    SpeedTerm,
    StructuralModel,
    UncertainTerm,
    structural_from_nominal,
    two_mass_example,
)

__all__ = [
    "FEEDPUMP_DELTAS",
    "FEEDPUMP_DELTAS_NORMALISED",
    "STEEL",
    "BeamRotor",
    "Bearing",
    "Deviation",
    "Disk",
    "FeedPumpGeometry",
    "ShaftElement",
    "SpeedTable",
    "SpeedTerm",
    "StructuralModel",
    "UncertainTerm",
    "beam_rotor_from_table",
    "element_matrices",
    "feedpump_example",
    "feedpump_geometry",
    "feedpump_parameters",
    "feedpump_rotor",
    "feedpump_speed_rpm",
    "from_ross",
    "load_beam_rotor",
    "structural_from_nominal",
    "two_mass_example",
    "uniform_shaft",
]
