# Variants of results/compare-turn*-trimmed/: the three best registered turns with each robot's turn
# trimmed first (`quadsim compare --trim-turn 360`: a calibration turn, then turn_scale x 360 / its yaw,
# as a builder trims a real robot with `quadsim trim-turn`). Registered variants, by name.
include: [sweep_rest, sweep_clear, sweep_hold]
