"""Default Mach and angle-of-attack grids shared by the aerodynamic tables and the trajectory.

The grids are structure (array sizes), so they are component options; the two components
must be given the same grids. The Mach grid is refined through the transonic drag rise.
"""

import numpy as np

#: Mach numbers of the aerodynamic tables (-), 0 to 8, refined between 0.6 and 1.6.
DEFAULT_MACH = np.unique(
    np.concatenate(
        [
            np.arange(0.0, 0.6, 0.1),
            np.arange(0.6, 1.6, 0.05),
            np.arange(1.6, 3.0, 0.1),
            np.arange(3.0, 8.0 + 1e-9, 0.25),
        ]
    ).round(6)
)

#: Angles of attack of the aerodynamic tables (deg), -8 to +1 as in the paper.
DEFAULT_ALPHA_DEG = np.arange(-8.0, 1.0 + 1e-9, 1.0)

#: Vehicle configurations of the tables, in flight order.
CONFIGURATIONS = ("full_stack", "after_stage1_separation", "after_fairing_jettison")
