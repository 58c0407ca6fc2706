"""Parameter sets: frozen dataclasses in SI units, loaded from and dumped to TOML."""

from .io import (
    ParameterError,
    builtin_names,
    dump,
    dumps,
    equal,
    load,
    load_robot,
    resolve,
    to_dict,
)
from .schema import (
    BushingFriction,
    CableMaterial,
    Cables,
    Driver,
    ForceSensors,
    HarmonicFriction,
    Kinematics,
    Links,
    Motor,
    Robot,
    Routing,
    ScrewNut,
)

__all__ = [
    "BushingFriction", "CableMaterial", "Cables", "Driver", "ForceSensors",
    "HarmonicFriction", "Kinematics", "Links", "Motor", "ParameterError", "Robot",
    "Routing", "ScrewNut", "builtin_names", "dump", "dumps", "equal", "load", "load_robot",
    "resolve", "to_dict",
]
