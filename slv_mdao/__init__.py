"""slv_mdao: conceptual design optimization of small solid-propellant launch vehicles.

An OpenMDAO plugin: disciplines (propulsion, mass, aerodynamics, trajectory) are
``om.ExplicitComponent`` s wired in an MDF group and driven by pymoo's mixed-variable GA
through ``om.pymooDriver``.
"""

__version__ = "0.1.0"
