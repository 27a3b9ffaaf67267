"""A catalog (bought) motor selected by an integer design variable."""

from __future__ import annotations

from slv_mdao.adapter import LeanExplicitComponent, variable_views

#: Catalog attributes exposed as outputs: name -> (attribute, units, description).
MOTOR_OUTPUTS = {
    "grain_mass": ("grain_mass", "kg", "propellant (grain) mass of the selected motor"),
    "motor_mass": ("motor_mass", "kg", "total (loaded) mass of the selected motor"),
    "inert_mass": ("inert_mass", "kg", "inert mass (motor mass less grain) dropped at separation"),
    "diameter": ("diameter", "m", "outer diameter of the selected motor"),
    "length": ("length", "m", "overall length of the selected motor"),
    "thrust": ("thrust", "N", "effective thrust of the selected motor, held constant in flight"),
    "mass_flow": ("mass_flow", "kg/s", "propellant mass flow of the selected motor"),
    "burn_time": ("burn_time", "s", "burn time of the selected motor"),
    "isp": ("isp", "m/s", "effective specific impulse of the selected motor"),
    "unit_cost": ("unit_cost", "MUSD", "purchase price of one motor (catalog estimate)"),
    "lead_time": ("lead_time", "month", "procurement lead time of the motor (catalog estimate)"),
    "catalog_id": ("id", None, "catalog id of the selected motor"),
}
#: The outputs in the order they are declared (and lie in the output vector).
_OUTPUT_ORDER = tuple(MOTOR_OUTPUTS)


class CatalogMotorComp(LeanExplicitComponent):
    """The data of one catalog motor, picked by an integer index into an ordered candidate list.

    The index is a discrete input (``motor_index``, 0-based); the outputs are the selected
    record's columns in SI units. There are no continuous inputs, so there are no partials:
    a gradient-based optimizer sees the motor data as constants, which is what they are.

    Options
    -------
    candidates : list of MotorRecord
        The ordered candidate motors (see :func:`slv_mdao.data.catalog.order_candidates`).
    """

    def initialize(self) -> None:
        """Declare the options."""
        self.options.declare("candidates", types=list, desc="ordered list of candidate MotorRecord")

    def setup(self) -> None:
        """Declare the inputs, outputs and partials."""
        cands = self.options["candidates"]
        if not cands:
            raise ValueError(f"{self.msginfo}: empty candidate list")
        self.add_discrete_input(
            "motor_index", val=0, desc="0-based index into the ordered candidate motor list"
        )
        first = cands[0]
        for name, (attr, units, desc) in MOTOR_OUTPUTS.items():
            self.add_output(name, val=float(getattr(first, attr)), units=units, desc=desc)

    def compute(self, inputs, outputs, discrete_inputs, discrete_outputs):
        """Compute the outputs from the inputs."""
        inputs, outputs = variable_views(self, inputs), variable_views(self, outputs)
        cands = self.options["candidates"]
        idx = int(discrete_inputs["motor_index"])
        if not 0 <= idx < len(cands):
            raise ValueError(f"{self.msginfo}: motor_index = {idx} outside 0..{len(cands) - 1}")
        rec = cands[idx]
        if getattr(outputs, "scalar_names", None) == _OUTPUT_ORDER:
            outputs.array[:] = [float(getattr(rec, attr)) for attr, _, _ in MOTOR_OUTPUTS.values()]
            return
        for name, (attr, _, _) in MOTOR_OUTPUTS.items():
            outputs[name] = float(getattr(rec, attr))
