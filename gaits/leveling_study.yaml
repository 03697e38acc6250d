# Variants of results/compare-turn-leveled*/: the three best registered turns on robots whose feet were
# leveled first (`quadsim compare --level-feet 0.1`: each foot's height measured to +-0.1 mm with the
# body on a block, then the servo offsets corrected, as `quadsim level` does for a real robot), with and
# without each robot's turn trimmed as well (`--trim-turn 360`). Registered variants, by name.
include: [sweep_rest, sweep_clear, sweep_hold]
