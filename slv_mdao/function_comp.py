"""``FunctionComp``: a component defined by a closed-form function of scalars.

Several disciplines are a short chain of closed-form equations written as a plain function
(tested directly) with its inputs and outputs described in two tables. This base class
turns such a function into an ``om.ExplicitComponent``: every input and output gets its
units and description from the tables. Partials are analytic when the subclass gives the
function's derivatives (``derivatives``), else complex step; see ``docs/derivatives.md``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from slv_mdao.adapter import LeanExplicitComponent, variable_views


def check_partials_options(default) -> dict:
    """How ``check_partials`` checks the partials with respect to an input of default ``default``.

    Central differences with a step of 1e-5 times the input's current magnitude, never below
    1e-6 times the magnitude of its default (1e-6 in the input's units when the default is
    0): a relative step where the input's scale is small (burn rate, 6.7e-3 m/s), a step
    that stays meaningful where the current value is zero (``fixed_cost``). Analytic
    partials are exact to rounding, so the check measures the central difference's own
    error (~1e-9 relative).
    """
    scale = float(np.max(np.abs(default))) or 1.0
    return {
        "method": "fd",
        "form": "central",
        "step": 1e-5,
        "step_calc": "rel_avg",
        "minimum_step": 1e-6 * scale,
    }


class CheckedComponent(LeanExplicitComponent):
    """``om.ExplicitComponent`` whose inputs carry their ``check_partials`` settings.

    ``add_input`` also calls ``set_check_partial_options`` with
    :func:`check_partials_options` of the input's default, so that
    ``prob.check_partials()`` on a whole model compares every component's partials with a
    suitable central difference whatever the magnitudes of its inputs (OpenMDAO's default,
    a forward difference of absolute step 1e-6, is noise for a pressure in Pa). These
    settings take precedence over the arguments of ``check_partials``; a test that
    compares with complex step sets ``set_check_partial_options(wrt='*', method='cs',
    step=1e-40, step_calc='abs')`` after setup.
    """

    def add_input(self, name, val=1.0, **kwargs):
        """``om.ExplicitComponent.add_input``, plus the input's check settings."""
        meta = super().add_input(name, val=val, **kwargs)
        self.set_check_partial_options(wrt=name, **check_partials_options(val))
        return meta


def gradient(*terms: tuple[object, Mapping[str, object]]) -> dict[str, object]:
    """Gradient of a linear combination ``sum(c_i * x_i)`` from the gradients of the ``x_i``.

    Parameters
    ----------
    *terms : (coefficient, gradient) pairs
        ``gradient`` maps input name to the partial derivative of ``x_i``.

    Returns
    -------
    dict
        Input name -> partial derivative; only the inputs that appear in some term.
    """
    out: dict[str, object] = {}
    for coef, grad in terms:
        for name, val in grad.items():
            out[name] = out[name] + coef * val if name in out else coef * val
    return out


class FunctionComp(CheckedComponent):
    """Explicit component from ``INPUTS``, ``OUTPUTS``, ``function`` and ``derivatives``.

    Subclasses set ``INPUTS = {name: (default, units, desc)}`` (in the order of
    ``function``'s arguments; scalars), ``OUTPUTS = {name: (units, desc)}`` and
    ``function = staticmethod(f)`` where ``f`` returns a dict holding every output.

    Partials:

    - analytic, if the subclass sets ``derivatives = staticmethod(df)``, where ``df`` takes the
      arguments of ``f`` and returns ``{(output, input): derivative}`` for the pairs that
      depend on each other and only those: the declared sparsity is the set of keys
      ``df`` returns (evaluated once at the defaults during setup, so it must not depend on
      the values);
    - otherwise complex step (``f`` must be complex-step safe), declared for the pairs of
      ``DEPENDENCIES = {output: (inputs, ...)}`` (an output not listed depends on every
      input).

    ``check_partials`` uses :func:`check_partials_options` (central differences).
    """

    INPUTS: dict[str, tuple] = {}
    OUTPUTS: dict[str, tuple] = {}
    DEPENDENCIES: dict[str, tuple[str, ...]] = {}
    function: Callable[..., dict]
    derivatives: Callable[..., dict] | None = None

    def setup(self) -> None:
        """Declare the inputs, outputs and partials."""
        self._input_order = tuple(self.INPUTS)
        self._output_order = tuple(self.OUTPUTS)
        for name, (val, units, desc) in self.INPUTS.items():
            self.add_input(name, val=val, units=units, desc=desc)
        for name, (units, desc) in self.OUTPUTS.items():
            self.add_output(name, val=1.0, units=units, desc=desc)
        if self.derivatives is not None:
            defaults = self.derivatives(*(val for val, _, _ in self.INPUTS.values()))
            self._partial_keys = tuple(defaults)
            for of, wrt in self._partial_keys:
                self.declare_partials(of, wrt)
        else:
            for of in self.OUTPUTS:
                self.declare_partials(of, list(self.DEPENDENCIES.get(of, self.INPUTS)), method="cs")

    def _arguments(self, inputs) -> list:
        """The function's arguments: numpy scalars for the (1,)-shaped inputs.

        numpy's ufuncs on a 1-element array cost about as much as on a 1,000-element one
        (0.5-1 microsecond of dispatch each); on a numpy scalar they take a tenth of that,
        and these functions chain a hundred of them. A scalar keeps the vector's dtype
        (float, or complex under complex step).
        """
        views = variable_views(self, inputs)
        if getattr(views, "scalar_names", None) == self._input_order:
            return list(views.array)  # every input a scalar, in the function's order
        args = map(views.__getitem__, self.INPUTS)
        return [v[0] if getattr(v, "shape", None) == (1,) else v for v in args]

    def compute(self, inputs, outputs):
        """Compute the outputs from the inputs."""
        res = self.function(*self._arguments(inputs))
        outputs = variable_views(self, outputs)
        order = self._output_order
        if getattr(outputs, "scalar_names", None) == order:
            outputs.array[:] = [res[name] for name in order]  # one write, every output scalar
            return
        for name in self.OUTPUTS:
            outputs[name] = res[name]

    def compute_partials(self, inputs, partials):
        """Analytic partials from ``derivatives`` (nothing to do for complex step)."""
        if self.derivatives is None:
            return
        jac = self.derivatives(*self._arguments(inputs))
        for key in self._partial_keys:
            partials[key] = jac[key]
