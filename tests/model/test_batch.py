"""BatchEvaluator: each design's outcome is the single-design problem's, row by row."""

import numpy as np
import pytest

from slv_mdao.model.batch import BatchEvaluator
from slv_mdao.model.problem import build_problem


@pytest.fixture(scope="module")
def paper(paper_case):
    prob = build_problem(paper_case)
    prob.run_model()
    return prob


def _designs(case, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        d = {name: rng.uniform(v.lower, v.upper) for name, v in case.variables.items()}
        d["stage1_motor_index"] = int(rng.integers(len(case.candidates["stage1_motor"])))
        d["stage2_motor_index"] = int(rng.integers(len(case.candidates["stage2_motor"])))
        out.append(d)
    return out


def _alone(case, design, params=None):
    prob = build_problem(case)
    for name, value in {**(params or {}), **design}.items():
        prob.set_val(name, value)
    prob.run_model()
    return prob.model.get_nonlinear_vectors()[1].asarray().copy()


def test_design_by_design_rows_are_the_single_problems_bit_for_bit(paper_case, paper):
    designs = _designs(paper_case, 4, seed=1)
    ev = BatchEvaluator(paper, lambda n: build_problem(paper_case, n_designs=n), size=1)
    outcomes = ev.evaluate(designs)
    assert not ev.population_model
    for design, (row, exc) in zip(designs, outcomes, strict=True):
        assert exc is None
        assert np.array_equal(row, _alone(paper_case, design), equal_nan=True)
    assert ev.model_runs == 4


def test_parameters_set_on_the_reference_reach_the_rows(paper_case):
    prob = build_problem(paper_case)
    prob.set_val("payload_mass", 140.0)
    prob.run_model()
    ev = BatchEvaluator(prob, lambda n: build_problem(paper_case, n_designs=n), size=1)
    design = _designs(paper_case, 1, seed=2)[0]
    ((row, exc),) = ev.evaluate([design])
    assert exc is None
    assert np.array_equal(row, _alone(paper_case, design, {"payload_mass": 140.0}), equal_nan=True)
    assert not np.array_equal(row, _alone(paper_case, design), equal_nan=True)


def test_a_design_that_raises_is_returned_as_its_exception(paper_case, paper):
    def factory(n):
        prob = build_problem(paper_case, n_designs=n)
        comp = prob.model.stage3

        def boom(inputs, outputs):
            raise RuntimeError("stage 3 cannot be sized")

        comp.compute = boom
        return prob

    ev = BatchEvaluator(paper, factory, size=1)
    ((row, exc),) = ev.evaluate(_designs(paper_case, 1, seed=3))
    assert row is None and "cannot be sized" in str(exc)


def test_a_model_that_refuses_a_population_is_evaluated_design_by_design(paper_case, paper):
    def factory(n):
        if n > 1:
            raise NotImplementedError("one design only")
        return build_problem(paper_case)

    ev = BatchEvaluator(paper, factory, size=8)
    assert not ev.population_model
    assert "one design only" in ev.refused
    designs = _designs(paper_case, 2, seed=4)
    rows = ev.evaluate(designs)
    assert all(exc is None for _, exc in rows)
    assert np.array_equal(rows[1][0], _alone(paper_case, designs[1]), equal_nan=True)


def _square_problem(n):
    """y = x**2 for n designs (NaN for x < 0, where the single model raises)."""
    import openmdao.api as om

    class Square(om.ExplicitComponent):
        def setup(self):
            self.add_input("x", np.zeros(n), units=None, desc="x")
            self.add_output("y", np.zeros(n), units=None, desc="y")

        def compute(self, inputs, outputs):
            x = inputs["x"]
            if n == 1 and x[0] < 0:
                raise om.AnalysisError("negative")
            outputs["y"] = np.where(x < 0, np.nan, x**2)

    prob = om.Problem(reports=False)
    prob.model.add_subsystem("ivc", om.IndepVarComp("x", np.zeros(n)), promotes=["*"])
    prob.model.add_subsystem("sq", Square(), promotes=["*"])
    prob.setup()
    prob.final_setup()
    return prob


def test_chunk_sizes_a_generation_a_few_designs_and_one():
    built = []

    def factory(n):
        built.append(n)
        return _square_problem(n)

    ev = BatchEvaluator(_square_problem(1), factory, size=16)
    designs = [{"x": float(v)} for v in (-1.0, 2.0, 3.0, 0.5, 1.5, 4.0, 5.0, 6.0, 7.0)]
    outcomes = ev.evaluate(designs)
    assert built == [16, 1]  # the generation's model, then the failing design alone
    assert outcomes[0][0] is None and "negative" in str(outcomes[0][1])
    assert [row[1] for row, _ in outcomes[1:]] == [v["x"] ** 2 for v in designs[1:]]
    assert ev.evaluate([{"x": 3.0}, {"x": 2.0}, {"x": 1.0}])[2][0][1] == 1.0
    assert built == [16, 1, 4]  # three designs: a model of four, not of sixteen
    ev.evaluate([{"x": 3.0}])
    assert built == [16, 1, 4, 2]  # one design: a population model of two
    runs = ev.model_runs
    ev.evaluate([{"x": float(v)} for v in range(40)])  # more than a model: in chunks
    assert ev.model_runs == runs + 3
    assert built == [16, 1, 4, 2, 8]  # 16 + 16 + 8: the last chunk, half a model, in eight
    ev.evaluate([{"x": float(v)} for v in range(5)])
    assert built == [16, 1, 4, 2, 8]  # five designs: the model of eight, built once


def test_a_designs_row_is_the_same_in_any_batch(paper_case, paper):
    """Population models of 8, 4 and 2: each design's row bit for bit the same wherever it
    sits (a polish's lone base point, one rank's share, a whole generation); and within
    1e-12 of the single-design problem's."""
    designs = _designs(paper_case, 6, seed=7)
    ev = BatchEvaluator(paper, lambda n: build_problem(paper_case, n_designs=n), size=8)
    assert ev.population_model
    whole = ev.evaluate(designs)
    apart = ev.evaluate(designs[4:0:-1])  # four designs, reversed: a model of four
    alone = ev.evaluate([designs[3]])  # one design: a model of two
    assert all(exc is None for _, exc in whole + apart + alone)
    for k, (row, _) in zip(range(4, 0, -1), apart, strict=True):
        assert np.array_equal(row, whole[k][0], equal_nan=True)
    assert np.array_equal(alone[0][0], whole[3][0], equal_nan=True)
    single = _alone(paper_case, designs[2])
    np.testing.assert_allclose(whole[2][0], single, rtol=1e-12, atol=1e-300)
