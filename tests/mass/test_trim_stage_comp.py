"""The trim stage's mass: the rocket equation, and its partials."""

import math

import openmdao.api as om
import pytest
from openmdao.utils.assert_utils import assert_check_partials

from slv_mdao.data.earth import G0
from slv_mdao.mass.trim_stage_comp import TrimStageComp, trim_stage_mass


def test_the_propellant_gives_the_stack_its_velocity_budget():
    """60 m/s at 220 s for 200 kg of payload stack and 15 kg dry: 6.063 kg (by hand:
    215 (exp(60 / 2157.5) - 1)); burnt, the stack has gained exactly 60 m/s."""
    out = trim_stage_mass(60.0, 15.0, 220.0, 100.0, 50.0, 50.0)
    assert out["trim_propellant_mass"] == pytest.approx(6.0632, abs=1e-4)
    full = 215.0 + out["trim_propellant_mass"]
    assert G0 * 220.0 * math.log(full / 215.0) == pytest.approx(60.0, rel=1e-12)
    assert out["trim_module_mass"] == pytest.approx(15.0 + out["trim_propellant_mass"])
    assert trim_stage_mass(0.0, 15.0, 220.0, 100.0, 50.0, 50.0)["trim_module_mass"] == 15.0


def test_partials():
    p = om.Problem(reports=False)
    p.model.add_subsystem("t", TrimStageComp())
    p.setup(force_alloc_complex=True)
    p.run_model()
    assert_check_partials(p.check_partials(out_stream=None), atol=1e-6, rtol=1e-6)
    p.model.t.set_check_partial_options(wrt="*", method="cs", step=1e-40, step_calc="abs")
    assert_check_partials(p.check_partials(out_stream=None), atol=1e-10, rtol=1e-10)


def _make(n):
    return TrimStageComp(n_designs=n)


def test_batch_equals_single_designs_and_population_partials():
    from slv_mdao.testing import (
        assert_batch_equals_singles,
        default_inputs,
        population_partials,
        random_design_rows,
    )

    rows = random_design_rows(default_inputs(_make), 5, seed=3)
    assert_batch_equals_singles(_make, rows)
    assert_check_partials(population_partials(_make, rows), atol=1e-10, rtol=1e-10)
