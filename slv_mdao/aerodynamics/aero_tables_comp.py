"""OpenMDAO component: drag and lift tables of the three flight configurations."""

from __future__ import annotations

import numpy as np
import openmdao.api as om

from slv_mdao.adapter import exclude_from_check_partials
from slv_mdao.aerodynamics.body_buildup import launcher_aero_tables
from slv_mdao.aerodynamics.buildup_kernel import (
    PARAMETERS,
    aero_tables,
    aero_tables_batch,
    grid_terms,
)
from slv_mdao.aerodynamics.grids import CONFIGURATIONS, DEFAULT_ALPHA_DEG, DEFAULT_MACH
from slv_mdao.data.geometry import PAYLOAD_SECTION_LENGTH
from slv_mdao.population import declare_n_designs, design_shape

_N_CONFIG = len(CONFIGURATIONS)
#: Position of the transition half-angle (deg input, rad kernel) in the kernel parameters.
_ANGLE = PARAMETERS.index("transition_half_angle")


class AeroTablesComp(om.ExplicitComponent):
    """Semi-empirical CD/CL tables of a slender three-stage launcher (replaces Missile DATCOM).

    A component build-up (skin friction with compressibility and roughness, ogive-nose and
    transition wave drag, base drag coasting/firing, hemispherical payload forebody after
    fairing jettison, Jorgensen slender-body + crossflow normal force) recomputed for each
    vehicle; see :mod:`slv_mdao.aerodynamics.body_buildup` and ``docs/aerodynamics.md`` for
    equations, sources and validation.

    Stacking, nose to base: tangent-ogive nose + fairing cylinder (``fairing_diameter``),
    stage-3 section, stage-2 section, stage-1 section. A diameter change is a cone of
    ``transition_half_angle`` inside the section of the larger diameter (flare at the top of
    a larger lower section, boattail at the bottom of a larger upper one). Configurations:
    0 full stack; 1 after stage-1 separation (base at the bottom of the stage-2 section);
    2 after stage-2 separation and fairing jettison (payload section at the stage-3 diameter
    with a hemispherical top, on the stage-3 section).

    Options
    -------
    mach : ndarray
        Mach grid (-), default :data:`~slv_mdao.aerodynamics.grids.DEFAULT_MACH`.
    alpha_deg : ndarray
        Angle-of-attack grid (deg), default
        :data:`~slv_mdao.aerodynamics.grids.DEFAULT_ALPHA_DEG`.
    n_designs : int
        Number of independent designs (:mod:`slv_mdao.population`); at N > 1 every scalar
        input is ``(N,)``, ``nozzle_exit_area_ratio`` ``(N, 3)`` and every output gets a
        leading design axis (``CD`` ``(N, 3, 2, n_mach, n_alpha)``, ``CL``
        ``(N, 3, n_mach, n_alpha)``, ``reference_area`` ``(N, 3)``).

    Outputs
    -------
    CD : (3, 2, n_mach, n_alpha)
        Drag coefficient (wind axes), [configuration, power (0 coast, 1 firing), Mach, alpha],
        on ``reference_area[configuration]``.
    CL : (3, n_mach, n_alpha)
        Lift coefficient (wind axes), negative for negative alpha.
    reference_area : (3,)
        Largest cross-section of each configuration (m**2).

    Notes
    -----
    Partials: none declared. In the launcher model the tables are differentiated together
    with the trajectory that reads them, by the semi-total finite differences of
    :class:`~slv_mdao.trajectory.trajectory_group.TrajectoryGroup` (``docs/derivatives.md``):
    partials of the ~5,500 table entries would never be used. The kernels are complex-step
    safe in all inputs (the grids are real options), so a group holding this component
    alone can use ``approx_totals(method='cs')``.

    Real inputs go through :func:`~slv_mdao.aerodynamics.buildup_kernel.aero_tables`
    (compiled loops, about 0.05 ms on the default grids), which gives the numpy build-up's
    tables bit for bit; complex-stepped inputs through the numpy build-up (about 0.3 ms).

    At ``n_designs > 1`` the rows whose geometry changed since the previous call (the reuse
    of the one-design component, per design; a row holding a NaN is rebuilt every time) are
    built together, in one call of
    :func:`~slv_mdao.aerodynamics.buildup_kernel.aero_tables_batch` (about 0.02 ms per
    design at N = 100), whose row ``i`` is the one-design component's tables at design
    ``i``, bit for bit; complex-stepped rows go through the numpy build-up, row by row.
    """

    def initialize(self):
        """Declare the grid options and the number of designs."""
        declare_n_designs(self.options)
        self.options.declare(
            "mach", default=DEFAULT_MACH, types=np.ndarray, desc="Mach grid of the tables (-)"
        )
        self.options.declare(
            "alpha_deg",
            default=DEFAULT_ALPHA_DEG,
            types=np.ndarray,
            desc="angle-of-attack grid of the tables (deg)",
        )

    def setup(self):
        """Declare inputs and outputs (no partials: see the class docstring)."""
        n_m = len(self.options["mach"])
        n_a = len(self.options["alpha_deg"])
        n = self.options["n_designs"]

        def add(name, val, **kwargs):
            shape = design_shape(n, np.shape(val))
            self.add_input(name, np.broadcast_to(val, shape), shape=shape, **kwargs)

        add("nose_length", 2.0, units="m", desc="length of the fairing's tangent-ogive nose")
        add("fairing_diameter", 1.4, units="m", desc="fairing (payload shroud) outer diameter")
        add(
            "fairing_cylinder_length",
            1.5,
            units="m",
            desc="cylindrical part of the fairing below the nose",
        )
        add("stage3_diameter", 1.4, units="m", desc="outer diameter of the stage-3 section")
        add(
            "stage3_section_length",
            2.5,
            units="m",
            desc="section below the fairing holding stage 3, incl. the 2/3 interstage",
        )
        add("stage2_diameter", 1.39, units="m", desc="outer diameter of the stage-2 section")
        add(
            "stage2_section_length",
            3.5,
            units="m",
            desc="stage-2 section, incl. the 1/2 interstage",
        )
        add("stage1_diameter", 1.39, units="m", desc="outer diameter of the stage-1 section")
        add("stage1_section_length", 6.0, units="m", desc="stage-1 section, down to the base")
        add(
            "payload_section_length",
            PAYLOAD_SECTION_LENGTH,
            units="m",
            desc="payload + modules above stage 3, exposed after fairing jettison "
            "(modelled at the stage-3 diameter with a hemispherical top)",
        )
        add(
            "transition_half_angle",
            15.0,
            units="deg",
            desc="half-angle of the conical flares/boattails between sections of different "
            "diameter",
        )
        add(
            "nose_bluntness_ratio",
            0.2,
            units=None,
            desc="diameter of the nose's spherical cap / fairing diameter (0: sharp ogive)",
        )
        add(
            "nozzle_exit_area_ratio",
            np.full(_N_CONFIG, 0.5),
            units=None,
            desc="nozzle exit area / base area of the firing motor in each configuration "
            "(stage 1, 2, 3), for the power-on base drag",
        )
        add(
            "surface_roughness",
            6.34e-6,
            units="m",
            desc="equivalent sand-grain roughness of the skin (6.34e-6 m: smooth paint)",
        )
        add(
            "ascent_altitude_per_mach",
            8000.0,
            units="m",
            desc="ascent assumption h = k*M for the skin-friction Reynolds number",
        )
        add(
            "density_scale_height",
            7200.0,
            units="m",
            desc="scale height of the exponential atmosphere used for the Reynolds number",
        )
        self.add_output(
            "CD",
            np.zeros(design_shape(n, (_N_CONFIG, 2, n_m, n_a))),
            units=None,
            desc="drag coefficient [configuration, power (0 coast, 1 motor firing), Mach, "
            "alpha] on reference_area[configuration]",
        )
        self.add_output(
            "CL",
            np.zeros(design_shape(n, (_N_CONFIG, n_m, n_a))),
            units=None,
            desc="lift coefficient [configuration, Mach, alpha] on reference_area[configuration]",
        )
        self.add_output(
            "reference_area",
            np.ones(design_shape(n, _N_CONFIG)),
            units="m**2",
            desc="largest cross-section area of each configuration",
        )
        # nothing declared, so nothing for check_partials to check
        exclude_from_check_partials(self)
        self._last = None  # (inputs, CD, CL, reference_area) of the last build-up
        self._grid = grid_terms(self.options["mach"], self.options["alpha_deg"])
        self._index = None  # where each kernel parameter sits in inputs.asarray()
        self._rows = None  # N > 1: (parameters (N, P), CD, CL, reference_area) of the last call

    def compute(self, inputs, outputs):
        """Build the tables for the current geometry (reused if the inputs are unchanged).

        The semi-total finite differences of ``TrajectoryGroup`` rerun this component for
        every perturbed input of the group; most of them are the trajectory's, which leave
        the geometry unchanged, so the tables of the previous call are reused (the build-up
        takes about 0.03 ms, a flight about 0.3 ms).
        """
        if self.options["n_designs"] > 1:
            self._compute_rows(inputs, outputs)
            return
        values = inputs.asarray()
        if self._last is not None and np.array_equal(values, self._last[0]):
            _, cd, cl, s_ref = self._last
        else:
            cd, cl, s_ref = self._build(inputs)
            self._last = (values.copy(), cd, cl, s_ref)
        outputs["CD"] = cd
        outputs["CL"] = cl
        outputs["reference_area"] = s_ref

    def _compute_rows(self, inputs, outputs):
        """:meth:`compute` of N designs: the changed rows rebuilt together, the others reused."""
        n = self.options["n_designs"]
        p = self._parameter_rows(inputs)
        cached = self._rows
        if cached is None or cached[0].dtype != p.dtype:
            changed = np.arange(n)
        else:
            last, cd, cl, s_ref = cached
            # NaN != NaN: a row holding a NaN is rebuilt every time, as at N = 1
            changed = np.flatnonzero(np.any(p != last, axis=1))
        if changed.size:
            whole = changed.size == n
            built = self._build_rows(p if whole else p[changed])
            if whole:  # the batch's own arrays, no copy
                cd, cl, s_ref = built
            else:
                cd[changed], cl[changed], s_ref[changed] = built
        self._rows = (p, cd, cl, s_ref)
        outputs["CD"] = cd
        outputs["CL"] = cl
        outputs["reference_area"] = s_ref

    def _parameter_rows(self, inputs) -> np.ndarray:
        """The kernel's :data:`PARAMETERS` of every design, (N, P), read by name (deg)."""
        n = self.options["n_designs"]
        columns = []
        for name in PARAMETERS:
            base, _, k = name.rpartition("_")
            if name not in inputs and base in inputs:  # an entry of a per-design vector
                columns.append(np.reshape(inputs[base], (n, -1))[:, int(k)])
            else:
                columns.append(np.reshape(inputs[name], (n,)))
        return np.stack(columns, axis=1)

    def _build_rows(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The tables of designs from their parameter rows (K, P), transition angle in deg.

        Real rows: one call of the compiled batch build-up; complex-stepped rows: the numpy
        build-up, row by row. Returns CD (K, 3, 2, n_mach, n_alpha), CL (K, 3, n_mach,
        n_alpha) and the reference areas (K, 3).
        """
        if np.iscomplexobj(p):
            tables = [self._build_reference(self._row_inputs(row)) for row in p]
            return tuple(np.stack(t) for t in zip(*tables, strict=True))
        p = p.copy()
        p[:, _ANGLE] = p[:, _ANGLE] * (np.pi / 180.0)
        return aero_tables_batch(p, self._grid)

    @staticmethod
    def _row_inputs(p: np.ndarray) -> dict[str, np.ndarray]:
        """A parameter row as the one-design inputs :meth:`_build_reference` reads."""
        named: dict[str, list] = {}
        for name, value in zip(PARAMETERS, p, strict=True):
            base, _, k = name.rpartition("_")
            key = base if k.isdigit() else name
            named.setdefault(key, []).append(value)
        return {k: np.array(v) for k, v in named.items()}

    @staticmethod
    def _parameter_index(inputs, values):
        """Positions of the kernel's :data:`PARAMETERS` in ``inputs.asarray()``.

        The flat vector holds the inputs one after the other in the order the vector lists
        them; the positions so found are checked once against the values read by name (the
        only by-name reads of the component).
        """
        offsets, start = {}, 0
        for name in inputs:
            size = np.size(inputs[name])
            offsets[name] = range(start, start + size)
            start += size
        if start != values.size:
            raise RuntimeError("AeroTablesComp: inputs vector layout is not the declared one")
        index = []
        for name in PARAMETERS:
            base, _, k = name.rpartition("_")
            if name not in offsets and base in offsets:
                index.append(offsets[base][int(k)])
            else:
                index.append(offsets[name][0])
        index = np.array(index)
        named = [np.ravel(inputs[n])[0] for n in PARAMETERS[:12]]
        named += list(np.ravel(inputs["nozzle_exit_area_ratio"]))
        named += [np.ravel(inputs[n])[0] for n in PARAMETERS[15:]]
        if not np.array_equal(values[index], np.array(named), equal_nan=True):
            raise RuntimeError("AeroTablesComp: inputs vector layout is not the declared one")
        return index

    def _build(self, inputs):
        """CD, CL and reference areas: compiled kernel for real inputs, numpy for complex."""
        values = inputs.asarray()
        if np.iscomplexobj(values):
            return self._build_reference(inputs)
        if self._index is None:
            self._index = self._parameter_index(inputs, values)
        p = values[self._index]
        p[_ANGLE] = p[_ANGLE] * (np.pi / 180.0)
        return aero_tables(p, self._grid)

    def _build_reference(self, inputs):
        """CD, CL and reference areas from the numpy build-up (complex-step safe)."""
        return launcher_aero_tables(
            self.options["mach"],
            self.options["alpha_deg"],
            nose_length=inputs["nose_length"][0],
            fairing_diameter=inputs["fairing_diameter"][0],
            fairing_cylinder_length=inputs["fairing_cylinder_length"][0],
            stage3_diameter=inputs["stage3_diameter"][0],
            stage3_section_length=inputs["stage3_section_length"][0],
            stage2_diameter=inputs["stage2_diameter"][0],
            stage2_section_length=inputs["stage2_section_length"][0],
            stage1_diameter=inputs["stage1_diameter"][0],
            stage1_section_length=inputs["stage1_section_length"][0],
            payload_section_length=inputs["payload_section_length"][0],
            transition_half_angle=inputs["transition_half_angle"][0] * (np.pi / 180.0),
            nose_bluntness_ratio=inputs["nose_bluntness_ratio"][0],
            nozzle_exit_area_ratio=inputs["nozzle_exit_area_ratio"],
            surface_roughness=inputs["surface_roughness"][0],
            ascent_altitude_per_mach=inputs["ascent_altitude_per_mach"][0],
            density_scale_height=inputs["density_scale_height"][0],
        )
