"""The trim stage's mass: its dry mass and the propellant of its velocity budget.

Only in the model of a case with a ``[trim]`` table (:mod:`slv_mdao.data.trim`); its
``trim_module_mass`` is carried by the third stage and counted in the lift-off mass
(:class:`~slv_mdao.mass.vehicle_mass_comp.VehicleMassComp`).
"""

from __future__ import annotations

import numpy as np

from slv_mdao.data.earth import G0
from slv_mdao.data.trim import TRIM_DEFAULTS, TRIM_FIELDS, TRIM_MASS_INPUTS
from slv_mdao.function_comp import FunctionComp
from slv_mdao.mass.vehicle_mass_comp import INPUTS as MASS_INPUTS

_STACK = ("payload_mass", "instrument_module_mass", "deployment_module_mass")


def trim_stage_mass(
    trim_delta_v,
    trim_dry_mass,
    trim_specific_impulse,
    payload_mass,
    instrument_module_mass,
    deployment_module_mass,
) -> dict:
    """Propellant and total mass of a trim stage that gives its stack ``trim_delta_v``.

    The stage pushes the payload stack ``m_s = m_PAY + m_IM + m_PDM`` and itself; the
    rocket equation (Tsiolkovsky; Sutton and Biblarz, *Rocket Propulsion Elements*, 9th
    ed., 2017, chapter 4) with the exhaust speed ``c = g0 Isp`` gives, burnt out at
    ``m_s + m_dry``::

        m_p    = (m_s + m_dry) (exp(dv / (g0 Isp)) - 1)
        m_trim = m_dry + m_p

    Units: m/s, kg, s.
    """
    stack = payload_mass + instrument_module_mass + deployment_module_mass + trim_dry_mass
    propellant = stack * (np.exp(trim_delta_v / (G0 * trim_specific_impulse)) - 1.0)
    return {"trim_propellant_mass": propellant, "trim_module_mass": trim_dry_mass + propellant}


def trim_stage_mass_derivatives(
    trim_delta_v,
    trim_dry_mass,
    trim_specific_impulse,
    payload_mass,
    instrument_module_mass,
    deployment_module_mass,
) -> dict:
    """Analytic partials of :func:`trim_stage_mass`."""
    c = G0 * trim_specific_impulse
    growth = np.exp(trim_delta_v / c)
    stack = payload_mass + instrument_module_mass + deployment_module_mass + trim_dry_mass
    d_dv = stack * growth / c
    d_isp = -stack * growth * trim_delta_v / (c * trim_specific_impulse)
    out = {}
    for of, own in (("trim_propellant_mass", 0.0), ("trim_module_mass", 1.0)):
        out[of, "trim_delta_v"] = d_dv
        out[of, "trim_specific_impulse"] = d_isp
        out[of, "trim_dry_mass"] = growth - 1.0 + own
        for name in _STACK:
            out[of, name] = growth - 1.0
    return out


class TrimStageComp(FunctionComp):
    """Mass of the trim stage: ``m_p = (m_s + m_dry)(exp(dv / (g0 Isp)) - 1)``, ``m_dry + m_p``.

    Equations and source: :func:`trim_stage_mass`. Partials analytic.
    """

    INPUTS = {
        **{
            name: (TRIM_DEFAULTS[key], TRIM_FIELDS[key][1].units, TRIM_FIELDS[key][1].reason)
            for name, key in TRIM_MASS_INPUTS.items()
        },
        **{name: (MASS_INPUTS[name][0], "kg", MASS_INPUTS[name][1]) for name in _STACK},
    }
    OUTPUTS = {
        "trim_propellant_mass": ("kg", "propellant of the trim stage for its velocity budget"),
        "trim_module_mass": ("kg", "trim stage with its propellant, carried by the third stage"),
    }
    function = staticmethod(trim_stage_mass)
    derivatives = staticmethod(trim_stage_mass_derivatives)
