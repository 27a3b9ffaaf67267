"""Materials of the motor structure and the propellants, loaded and validated.

``materials.toml`` holds the third-stage case, insulation and nozzle materials,
``propellants.toml`` the propellants.

Each numeric property is checked against the range of the model parameter it sets
(:data:`slv_mdao.data.parameters.MATERIAL_RANGES` and ``PROPELLANT_RANGES``): the same
range that a case's ``[parameters]`` or ``--set`` is checked against, so that a value
refused on the command line cannot enter through a data file either.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

from slv_mdao.data.parameters import MATERIAL_RANGES, PROPELLANT_RANGES
from slv_mdao.data.ranges import Range
from slv_mdao.errors import InputError

#: Material groups and the numeric properties each must have.
REQUIRED = {group: tuple(fields) for group, fields in MATERIAL_RANGES.items()}


def _number(source: str, field: str, val: object, rng: Range) -> float:
    """``val`` as a float in ``rng``, or an InputError naming ``field``."""
    if not isinstance(val, (int, float)) or isinstance(val, bool):
        raise InputError(source, field, val, "must be a number")
    reason = rng.problem(float(val))
    if reason:
        raise InputError(source, field, val, reason)
    return float(val)


@dataclass(frozen=True)
class Material:
    """A material: group (case, insulation, nozzle), name and properties in SI units."""

    group: str
    name: str
    properties: dict[str, float]
    note: str = ""

    def __getitem__(self, key: str) -> float:
        return self.properties[key]


def load_materials() -> dict[str, dict[str, Material]]:
    """Load the built-in materials, validated.

    Returns
    -------
    dict
        ``{group: {name: Material}}``.
    """
    source = "builtin:materials.toml"
    raw = tomllib.loads(resources.files("slv_mdao.data").joinpath("materials.toml").read_text())
    out: dict[str, dict[str, Material]] = {}
    for group, names in raw.items():
        if group not in REQUIRED:
            raise InputError(source, group, names, f"unknown group; expected {list(REQUIRED)}")
        out[group] = {}
        for name, props in names.items():
            numeric = {
                key: _number(source, f"{group}.{name}.{key}", props.get(key), rng)
                for key, rng in MATERIAL_RANGES[group].items()
            }
            if numeric.get("yield_strength", 0.0) > numeric.get("ultimate_strength", 1.0):
                raise InputError(
                    source,
                    f"{group}.{name}.yield_strength",
                    numeric["yield_strength"],
                    "above the ultimate strength (a material yields before it breaks)",
                )
            out[group][name] = Material(group, name, numeric, str(props.get("note", "")))
    return out


#: Numeric fields a propellant entry must have (SI units).
PROPELLANT_FIELDS = tuple(PROPELLANT_RANGES)


def load_propellants() -> dict[str, dict[str, float]]:
    """Load the built-in propellants (``propellants.toml``), validated.

    Returns
    -------
    dict
        ``{name: {field: value}}`` with the fields of :data:`PROPELLANT_FIELDS`.
    """
    source = "builtin:propellants.toml"
    raw = tomllib.loads(resources.files("slv_mdao.data").joinpath("propellants.toml").read_text())
    out: dict[str, dict[str, float]] = {}
    for name, props in raw.items():
        out[name] = {
            key: _number(source, f"{name}.{key}", props.get(key), rng)
            for key, rng in PROPELLANT_RANGES.items()
        }
    return out


#: The materials of the model's defaults (the paper case's): ``[model]`` names them.
DEFAULT_MATERIALS: dict[str, str] = {
    "case": "D6AC",
    "insulation": "EPDM",
    "nozzle": "carbon_phenolic",
}
#: The propellant of the model's defaults (the paper's thermochemistry).
DEFAULT_PROPELLANT = "paper_composite"


def material_inputs(
    case: str = DEFAULT_MATERIALS["case"],
    insulation: str = DEFAULT_MATERIALS["insulation"],
    nozzle: str = DEFAULT_MATERIALS["nozzle"],
) -> dict[str, float]:
    """The structure model's inputs that ``materials.toml`` sets, for the named materials.

    Parameters
    ----------
    case, insulation, nozzle : str
        Entries of the ``case``, ``insulation`` and ``nozzle`` groups.

    Returns
    -------
    dict
        ``case_strength``, ``case_density`` (the case steel), ``insulation_density``,
        ``insulation_erosion_rate`` (the insulator), ``nozzle_density``,
        ``nozzle_erosion_rate`` (the nozzle liner); SI units.
    """
    mats = load_materials()
    c, i, n = mats["case"][case], mats["insulation"][insulation], mats["nozzle"][nozzle]
    return {
        "case_strength": c["ultimate_strength"],
        "case_density": c["density"],
        "insulation_density": i["density"],
        "insulation_erosion_rate": i["erosion_rate"],
        "nozzle_density": n["density"],
        "nozzle_erosion_rate": n["erosion_rate"],
    }


def propellant_inputs(name: str = DEFAULT_PROPELLANT) -> dict[str, float]:
    """The motor model's inputs that ``propellants.toml`` sets for propellant ``name``.

    Parameters
    ----------
    name : str
        An entry of ``propellants.toml``.

    Returns
    -------
    dict
        ``gas_constant`` (J/(kg K)), ``chamber_temperature`` (K), ``specific_heat_ratio``.
    """
    p = load_propellants()[name]
    return {k: p[k] for k in ("gas_constant", "chamber_temperature", "specific_heat_ratio")}
