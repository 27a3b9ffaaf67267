"""RobustPymooDriver: a failed evaluation is an infeasible point and the run goes on."""

import numpy as np
import openmdao.api as om
import pytest

from slv_mdao.optimization.driver import RobustPymooDriver
from slv_mdao.population import declare_n_designs


class Flaky(om.ExplicitComponent):
    """f = (x - 1)**2 + k, g = x - 2 <= 0; raises or returns NaN in bands of x.

    Raises AnalysisError for 2.5 < x < 3.5, ZeroDivisionError for x < -2, NaN g for x >= 4.5.
    """

    def setup(self):
        self.add_input("x", 0.0, units=None, desc="design")
        self.add_discrete_input("k", 0, desc="integer design")
        self.add_output("f", 0.0, units=None, desc="objective")
        self.add_output("g", 0.0, units=None, desc="constraint")

    def compute(self, inputs, outputs, discrete_inputs, discrete_outputs):
        x = float(inputs["x"][0])
        if 2.5 < x < 3.5:
            raise om.AnalysisError("cannot fly here")
        if x < -2.0:
            raise ZeroDivisionError("a bug in a discipline")
        outputs["f"] = (x - 1.0) ** 2 + discrete_inputs["k"]
        outputs["g"] = np.nan if x >= 4.0 else x - 2.0


def make(tmp_path, catch="all"):
    p = om.Problem(reports=False)
    ivc = p.model.add_subsystem("ivc", om.IndepVarComp(), promotes=["*"])
    ivc.add_output("x", 3.0)
    ivc.add_discrete_output("k", 2)
    p.model.add_subsystem("c", Flaky(), promotes=["*"])
    p.model.add_design_var("x", lower=-5.0, upper=5.0)
    p.model.add_design_var("k", lower=0, upper=3)
    p.model.add_objective("f")
    p.model.add_constraint("g", upper=0.0)
    d = p.driver = RobustPymooDriver(optimizer="MixedVariableGA", disp=False, catch=catch)
    d.alg_settings["pop_size"] = 20
    d.run_settings["termination"] = ("n_gen", 15)
    d.run_settings["seed"] = 3
    d.add_recorder(om.SqliteRecorder(str(tmp_path / "c.sqlite")))
    p.setup()
    return p


def test_failures_are_infeasible_and_all_cases_recorded(tmp_path):
    p = make(tmp_path)  # the initial point x = 3 itself fails
    p.run_driver()
    d = p.driver
    counts = d.failure_counts
    assert counts["analysis_error"] > 0 and counts["other_exception"] > 0
    assert counts["non_finite"] > 0
    assert not d.fail
    assert p.get_val("x")[0] == pytest.approx(1.0, abs=0.05)
    assert p.get_val("k") == 0
    p.cleanup()
    cr = om.CaseReader(str(tmp_path / "c.sqlite"))
    cases = cr.list_cases("driver", out_stream=None)
    assert len(cases) == d.iter_count
    failed = [c for c in cases if not cr.get_case(c).success]
    assert len(failed) == sum(counts.values())
    assert "cannot fly here" in cr.get_case(failed[0]).msg or any(
        "cannot fly here" in cr.get_case(c).msg for c in failed
    )


def test_catch_analysis_error_only_lets_bugs_through(tmp_path):
    p = make(tmp_path, catch="analysis_error")
    with pytest.raises(ZeroDivisionError):
        p.run_driver()


class FlakyPopulation(om.ExplicitComponent):
    """:class:`Flaky` for ``n_designs`` designs at once: a failing design's row is NaN.

    At ``n_designs = 1`` it is :class:`Flaky` (it raises); in a population the designs it
    cannot evaluate get NaN outputs and the others are computed, as the launcher's model.
    """

    def initialize(self):
        declare_n_designs(self.options)

    def setup(self):
        n = self.options["n_designs"]
        self.add_input("x", np.zeros(n), units=None, desc="design")
        self.add_discrete_input("k", 0 if n == 1 else np.zeros(n, dtype=int), desc="integer")
        self.add_output("f", np.zeros(n), units=None, desc="objective")
        self.add_output("g", np.zeros(n), units=None, desc="constraint")

    def compute(self, inputs, outputs, discrete_inputs, discrete_outputs):
        n = self.options["n_designs"]
        x = inputs["x"]
        k = np.broadcast_to(discrete_inputs["k"], (n,))
        bad = ((x > 2.5) & (x < 3.5)) | (x < -2.0)
        if n == 1 and bad[0]:
            if x[0] < -2.0:
                raise ZeroDivisionError("a bug in a discipline")
            raise om.AnalysisError("cannot fly here")
        outputs["f"] = np.where(bad, np.nan, (x - 1.0) ** 2 + k)
        outputs["g"] = np.where(bad | (x >= 4.0), np.nan, x - 2.0)


def make_population(tmp_path, mode, n=1, driver=True):
    p = om.Problem(reports=False)
    ivc = p.model.add_subsystem("ivc", om.IndepVarComp(), promotes=["*"])
    ivc.add_output("x", np.full(n, 3.0))
    ivc.add_discrete_output("k", 2 if n == 1 else np.full(n, 2))
    p.model.add_subsystem("c", FlakyPopulation(n_designs=n), promotes=["*"])
    p.model.add_design_var("x", lower=-5.0, upper=5.0)
    p.model.add_design_var("k", lower=0, upper=3)
    p.model.add_objective("f")
    p.model.add_constraint("g", upper=0.0)
    if driver:
        d = p.driver = RobustPymooDriver(optimizer="MixedVariableGA", disp=False)
        d.alg_settings["pop_size"] = 20
        d.run_settings["termination"] = ("n_gen", 15)
        d.run_settings["seed"] = 3
        d.add_recorder(om.SqliteRecorder(str(tmp_path / f"{mode}.sqlite")))
        d.batch_mode = mode
        d.batch_factory = lambda m: make_population(tmp_path, mode, m, driver=False)
    p.setup()
    return p


def recorded(path):
    cr = om.CaseReader(str(path))
    rows = []
    for name in cr.list_cases("driver", out_stream=None):
        c = cr.get_case(name)
        last = c.msg.strip().splitlines()[-1] if c.msg else ""
        values = {k: repr(np.asarray(v).tolist()) for k, v in c.outputs.items()}  # NaN == NaN
        rows.append((name, c.success, last, values))
    return rows


def test_a_generation_evaluated_at_once_records_what_design_by_design_runs_record(tmp_path):
    runs = {}
    for mode in ("off", "by_design", "population"):
        p = make_population(tmp_path, mode)
        p.run_driver()
        d = p.driver
        runs[mode] = (dict(d.failure_counts), d.incumbent["iteration"], p.get_val("x").tolist())
        if mode != "off":
            assert d.batch.model_runs > 0
            assert d.batch.population_model == (mode == "population")
        p.cleanup()
    assert runs["off"] == runs["by_design"] == runs["population"]
    counts = runs["off"][0]
    assert (
        counts["analysis_error"] > 0 and counts["other_exception"] > 0 and counts["non_finite"] > 0
    )
    off = recorded(tmp_path / "off.sqlite")
    assert len(off) > 200
    assert recorded(tmp_path / "by_design.sqlite") == off
    assert recorded(tmp_path / "population.sqlite") == off


def test_a_generation_runs_the_population_model_once(tmp_path):
    p = make_population(tmp_path, "population")
    p.run_driver()
    d = p.driver
    # one run a generation (15), and one alone for each design the population could not
    # evaluate (its NaN row: the design's own failure is then the single model's)
    failed = sum(d.failure_counts.values())
    assert d.batch.model_runs <= 15 + failed
    assert d.batch.model_runs >= 15
    p.cleanup()


@pytest.mark.parametrize("vector", [False, True])
def test_a_batch_scored_at_once_is_each_row_scored_alone_bit_for_bit(vector):
    """``_ResponseLayout.score`` against ``values``, ``objective_and_g``, ``ranking_key`` and
    ``pymoo`` row by row: scaled responses, upper, lower and equality constraints, feasible,
    infeasible and non-finite rows, scalar constraints and (``vector``) one of three entries."""
    from slv_mdao.feasibility import ranking_key
    from slv_mdao.optimization.driver import _ResponseLayout

    p = om.Problem(reports=False)
    ivc = p.model.add_subsystem("ivc", om.IndepVarComp(), promotes=["*"])
    ivc.add_output("f", 1.0)
    ivc.add_output("a", np.zeros(3 if vector else 1))
    ivc.add_output("b", 0.0)
    ivc.add_output("c", 0.0)
    p.model.add_objective("f", ref=7.3, ref0=0.4)
    p.model.add_constraint("a", upper=1e-6, ref=3.1)
    p.model.add_constraint("b", lower=-0.2, upper=0.5)
    p.model.add_constraint("c", equals=0.25, ref=2.0)
    p.setup()
    p.final_setup()
    vec = p.model.get_nonlinear_vectors()[1]
    slices = {name: slice(a, b) for name, a, b in vec.ranges()}
    lay = _ResponseLayout(p.model, slices)
    rng = np.random.default_rng(5)
    rows = rng.normal(scale=1e-5, size=(40, len(vec.asarray())))
    rows[::3] = np.abs(rows[::3]) * -1.0  # feasible rows among infeasible ones
    rows[5, slices["ivc.f"]] = np.nan
    rows[8, slices["ivc.a"]] = np.inf
    for i, (finite, key, obj, g, big_f, big_g, big_h) in enumerate(lay.score(rows)):
        vals = lay.values(rows[i])
        assert finite == bool(np.isfinite(vals).all())
        f_1, g_1, h_1 = lay.pymoo(vals)
        assert np.array_equal(big_f, f_1, equal_nan=True)
        assert np.array_equal(big_g, g_1, equal_nan=True)
        assert np.array_equal(big_h, h_1, equal_nan=True)
        if not finite:
            assert key is None
            continue
        obj_1, gg = lay.objective_and_g(vals)
        assert obj == obj_1 and np.array_equal(g, gg)
        assert key == ranking_key(obj_1, gg)
    keys = [s[1] for s in lay.score(rows)]
    assert any(k is not None and k[0] == 0 for k in keys)
    assert any(k is not None and k[0] == 1 for k in keys)
