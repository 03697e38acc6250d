"""Balance, slip and tipping analysis of quadsim episode logs (pure numpy/scipy, no pybullet)."""
