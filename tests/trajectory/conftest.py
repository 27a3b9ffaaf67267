"""Shared fixtures of the trajectory tests: a hand-made stand-in aerodynamic table.

The aerodynamics discipline is developed in parallel; these tests never import it. The
stand-in is a 1.39 m body with CD(M) = 0.3 subsonic, a Gaussian bump to 0.6 at M = 1.1
decaying back to 0.3, +0.05 base drag with the motor off, and CL = 2 alpha (rad),
the same for the three configurations.
"""

import numpy as np
import pytest

from slv_mdao.aerodynamics.grids import DEFAULT_ALPHA_DEG, DEFAULT_MACH

BODY_DIAMETER = 1.39


def standin_tables(mach=DEFAULT_MACH, alpha_deg=DEFAULT_ALPHA_DEG, diameter=BODY_DIAMETER):
    """Return (CD (3,2,nm,na), CL (3,nm,na), reference_area (3,)) of the stand-in body."""
    m = np.asarray(mach, dtype=float)[:, None]
    a = np.radians(np.asarray(alpha_deg, dtype=float))[None, :]
    cd_on = 0.3 + 0.3 * np.exp(-(((m - 1.1) / 0.25) ** 2)) + 0.0 * a
    cd = np.empty((3, 2) + cd_on.shape)
    cd[:, 1] = cd_on
    cd[:, 0] = cd_on + 0.05
    cl = np.broadcast_to(2.0 * a + 0.0 * m, cd_on.shape)
    cl = np.stack([cl, cl, cl])
    return cd, cl, np.full(3, np.pi * diameter**2 / 4.0)


def table6_inputs(**overrides):
    """Inputs of the paper's Table 6 design with the stand-in tables (SI, degrees)."""
    cd, cl, sref = standin_tables()
    inputs = {
        # stage 1 = catalog motor 12, stage 2 = catalog motor 22 (effective thrust)
        "stage1_gross_mass": 16779.0,
        "stage1_propellant_mass": 15000.0,
        "stage1_thrust": 469054.0,
        "stage1_isp": 2314.0,
        "stage1_burn_time": 74.0,
        "stage1_exit_area": 0.0,
        "stage2_gross_mass": 5607.0,
        "stage2_propellant_mass": 5080.0,
        "stage2_thrust": 220345.0,
        "stage2_isp": 2776.0,
        "stage2_burn_time": 64.0,
        "stage2_exit_area": 0.0,
        # stage 3 of Table 7 (vacuum thrust, exit diameter ~0.72 m)
        "stage3_gross_mass": 893.6,
        "stage3_propellant_mass": 762.1,
        "stage3_thrust": 33820.0,
        "stage3_isp": 2702.8,
        "stage3_burn_time": 60.9,
        "stage3_exit_area": 0.41,
        "upper_mass": 200.0,
        "fairing_mass": 50.0,
        "vertical_time": 3.01,
        "pitchover_end_time": 21.57,
        "coast1_time": 4.46,
        "coast2_time": 372.61,
        "alpha_max": 5.731,
        "maneuver_param": 0.319,
        "CD": cd,
        "CL": cl,
        "reference_area": sref,
    }
    inputs.update(overrides)
    return inputs


# With ``--import-mode=importlib`` test modules cannot import this file: the helpers are
# handed to the tests as fixtures.
@pytest.fixture(name="table6_inputs")
def table6_inputs_fixture():
    """Factory ``table6_inputs(**overrides)`` of the Table 6 inputs."""
    return table6_inputs


@pytest.fixture(name="standin_tables")
def standin_tables_fixture():
    """Function ``standin_tables(mach, alpha_deg)`` of the stand-in aerodynamic tables."""
    return standin_tables
