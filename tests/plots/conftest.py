"""Fixtures of the figure tests: one small GA run and the model at its reported design."""

import pytest


@pytest.fixture(scope="session")
def plot_run(paper_case, tmp_path_factory):
    """A small finished run folder (10 x 3 GA) and its :class:`RunHistory`."""
    from slv_mdao.history import load_run
    from slv_mdao.optimize import optimize

    out = tmp_path_factory.mktemp("plot_run")
    optimize(paper_case, pop_size=10, generations=3, out_dir=out, progress=False)
    return load_run(out)


@pytest.fixture(scope="session")
def plot_point(plot_run):
    """The model at the run's reported design: problem, results, time series, geometry."""
    from slv_mdao.history import model_at
    from slv_mdao.plots.vehicle import vehicle_geometry
    from slv_mdao.problem import results_of, timeseries_of

    best, _ = plot_run.best()
    prob = model_at(plot_run.case, best.design)
    return {"prob": prob, "results": results_of(prob, plot_run.case),
            "timeseries": timeseries_of(prob), "geometry": vehicle_geometry(prob)}
