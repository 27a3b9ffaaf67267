"""``FunctionComp``: a component defined by a closed-form, complex-step-safe function.

Several disciplines are a short chain of closed-form equations written as a plain function
(tested directly) with its inputs and outputs described in two tables. This base class
turns such a function into an ``om.ExplicitComponent``: every input and output gets its
units and description from the tables, and the partials are complex step.
"""

from __future__ import annotations

from collections.abc import Callable

import openmdao.api as om


class FunctionComp(om.ExplicitComponent):
    """Explicit component from ``INPUTS``, ``OUTPUTS`` and ``function``.

    Subclasses set
    ``INPUTS = {name: (default, units, desc)}`` (in the order of ``function``'s arguments),
    ``OUTPUTS = {name: (units, desc)}`` and ``function = staticmethod(f)`` where ``f``
    returns a dict holding every output. Partials: ``method='cs'`` (``f`` must be
    complex-step safe).
    """

    INPUTS: dict[str, tuple] = {}
    OUTPUTS: dict[str, tuple] = {}
    function: Callable[..., dict]

    def setup(self) -> None:
        for name, (val, units, desc) in self.INPUTS.items():
            self.add_input(name, val=val, units=units, desc=desc)
        for name, (units, desc) in self.OUTPUTS.items():
            self.add_output(name, val=1.0, units=units, desc=desc)
        self.declare_partials("*", "*", method="cs")

    def compute(self, inputs, outputs):
        res = self.function(*(inputs[name] for name in self.INPUTS))
        for name in self.OUTPUTS:
            outputs[name] = res[name]
