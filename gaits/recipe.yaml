# The recipe: the recommended turn as a builder runs it on a real robot (README "On the real robot",
# docs/on-the-robot.md), read by quadsim.studies.validate; `quadsim validate` runs exactly this on
# fresh draws (gaits/seeds.yaml). Paths are relative to the package data (gaits/...).
variant: sweep_wide               # the recommended turn, registered in gaits/variants.yaml
turn_deg: 360                     # the turn each robot is commanded
level_feet_mm: 0.1                # first each foot's height read to +-0.1 mm and the servo offsets corrected (quadsim level)
trim_turn_deg: 360                # then one 360 deg calibration turn trims turn_scale (quadsim trim-turn)
thresholds: gaits/turn_pass.yaml  # the turn's pass criteria
