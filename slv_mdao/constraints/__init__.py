"""The 14 design constraints of the paper's Table 4, normalized to order one."""
