"""Objectives: gross lift-off mass (default), cost and development time, plus user plug-ins.

A user objective is an ``om.ExplicitComponent`` named in the case file as ``module:Class``,
or registered under this package's entry-point group ``slv_mdao.objectives``.
"""

from __future__ import annotations

from importlib.metadata import entry_points

ENTRY_POINT_GROUP = "slv_mdao.objectives"


def registered_objectives() -> dict[str, object]:
    """Objective components registered under the ``slv_mdao.objectives`` entry-point group."""
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}
