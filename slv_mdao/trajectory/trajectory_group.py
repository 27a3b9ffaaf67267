"""``TrajectoryGroup``: the aerodynamic tables and the ascent trajectory, differentiated together.

The trajectory reads ~5,500 table entries (``CD``, ``CL``) that the aerodynamic build-up
computes from 16 scalar geometry inputs. Finite differences of the compiled kernel with
respect to every table entry cost one flight each (about 1.5 s per gradient); this group
instead approximates the derivatives of its outputs with respect to its own scalar inputs
(``approx_totals``, a semi-total finite difference): two flights per scalar input that is
relevant to the problem's design variables and responses, 15 inputs (30 flights) at the
paper case. See ``docs/derivatives.md``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import openmdao.api as om

from slv_mdao.aerodynamics.aero_tables_comp import AeroTablesComp
from slv_mdao.population import declare_n_designs
from slv_mdao.trajectory.shifted_flights_comp import ShiftedFlightsComp
from slv_mdao.trajectory.trajectory_comp import (
    FLIGHT_OPTIONS,
    TrajectoryComp,
    declare_flight_options,
)


class TrajectoryGroup(om.Group):
    """Aerodynamic tables (``aero``) feeding the ascent trajectory (``flight``).

    Both subsystems are promoted with ``'*'``, so the variable names are those of
    :class:`~slv_mdao.aerodynamics.aero_tables_comp.AeroTablesComp` and
    :class:`~slv_mdao.trajectory.trajectory_comp.TrajectoryComp`. Neither declares
    partials: the group's derivatives are a semi-total finite difference
    (``approx_totals``, central by default, step ``fd_step`` times the input's magnitude)
    over the scalar inputs of the group that are relevant to the problem's design
    variables and responses (OpenMDAO drops the others), never over the table entries.
    The trajectory integrates a fixed number of RK4 steps per phase, so its outputs are
    smooth functions of these inputs; at the paper's design the central difference agrees
    with a central difference of the whole model to 6e-7 (forward: 8e-5, half the flights).

    Options
    -------
    mach, alpha_deg : ndarray
        Grids of the aerodynamic tables (Mach -, angle of attack deg), shared by both.
    atmosphere, gravity, aerodynamics, kick_steering, fairing_jettison, steps
        Model choices of :class:`~slv_mdao.trajectory.trajectory_comp.TrajectoryComp`.
    fd_step : float
        Relative finite-difference step of the semi-total derivatives.
    fd_form : {'forward', 'central'}
        Finite-difference form (central: twice the flights, truncation error O(step**2)).
    shifted_modes : tuple of str
        Failure modes of a reliability-based design (:mod:`slv_mdao.data.reliability`):
        a third subsystem, ``shifted``
        (:class:`~slv_mdao.trajectory.shifted_flights_comp.ShiftedFlightsComp`), flies
        the vehicle at each mode's shifted point; the finite differences cover it too.
        Empty (the default): none.
    n_designs : int
        Number of independent designs evaluated at once (:mod:`slv_mdao.population`),
        passed to both subsystems: one ``run_model`` builds the N designs' tables and flies
        them in one batch; row ``i`` of every output is the one-design group's at design
        ``i``, bit for bit.

    Notes
    -----
    Derivatives at ``n_designs = N > 1``: the same ``approx_totals`` is declared, with the
    step of each entry relative to that entry (``step_calc='rel_element'``, which is the
    one-design step of every design; ``'rel_avg'`` would average the step over the
    designs). It is correct (a design's outputs depend on its own inputs only, so the
    finite differences give the block-diagonal Jacobian) but not cheap: OpenMDAO perturbs
    one entry at a time and reruns the whole group, all N designs, for each, i.e. two
    batch runs (2 N flights) per entry of each relevant input, N times the single-design
    cost per design. No coloring is declared for it; nothing differentiates an N-design
    group yet (the genetic algorithm that evaluates populations needs no gradient).
    """

    def initialize(self) -> None:
        """Declare the grids, the model choices and the finite-difference settings."""
        declare_flight_options(self.options)
        declare_n_designs(self.options)
        self.options.declare(
            "fd_step",
            default=1e-6,
            types=float,
            desc="relative step of the semi-total finite differences",
        )
        self.options.declare(
            "shifted_modes",
            default=(),
            types=tuple,
            desc="failure modes whose shifted-point flights to add (reliability-based design)",
        )
        self.options.declare(
            "trim",
            default=False,
            types=bool,
            desc="the vehicle has a trim stage: the shifted flights are trimmed",
        )
        self.options.declare(
            "fd_form",
            default="central",
            values=["forward", "central"],
            desc="form of the semi-total finite differences",
        )

    def setup(self) -> None:
        """Add the two subsystems and the semi-total finite differences."""
        opt = self.options
        n = opt["n_designs"]
        self.add_subsystem(
            "aero",
            AeroTablesComp(mach=opt["mach"], alpha_deg=opt["alpha_deg"], n_designs=n),
            promotes=["*"],
        )
        self.add_subsystem(
            "flight",
            TrajectoryComp(**{k: opt[k] for k in FLIGHT_OPTIONS}, n_designs=n),
            promotes=["*"],
        )
        if opt["shifted_modes"]:
            self.add_subsystem(
                "shifted",
                ShiftedFlightsComp(
                    **{k: opt[k] for k in FLIGHT_OPTIONS},
                    modes=opt["shifted_modes"],
                    trim=opt["trim"],
                    n_designs=n,
                ),
                promotes=["*"],
            )
        # one design: relative to the input's magnitude; N designs: to each entry's own
        # (the one-design step of every design; see the class notes)
        self.approx_totals(
            method="fd",
            form=opt["fd_form"],
            step=opt["fd_step"],
            step_calc="rel_avg" if n == 1 else "rel_element",
        )

    def timeseries(
        self, inputs: Mapping[str, Any], design: int | None = None
    ) -> dict[str, np.ndarray]:
        """Time series of one flight (see :meth:`TrajectoryComp.timeseries`).

        Parameters
        ----------
        inputs
            Input values keyed by the trajectory component's input names (``'CD'``) or by
            names relative to this group (``'flight.CD'``, as ``get_io_metadata`` of the
            group gives them); other entries are ignored.
        design
            At ``n_designs > 1``, the design (row) to fly.

        Returns
        -------
        dict
            Arrays keyed by ``TIMESERIES_NAMES`` (angles in degrees).
        """
        prefix = "flight."
        values = {k.removeprefix(prefix): v for k, v in inputs.items()}
        return self.flight.timeseries(values, design=design)
