# Scenario ranges for a robot whose servos are calibrated to +-1 deg (`quadsim compare --scenario-ranges
# FILE`): issue 5's draw, except that every servo's residual assembly error, left after the firmware's
# per-servo offsets (SPEC 5), is within +-1 deg instead of +-3 deg; between the calibrated draw
# (+-0.5 deg) and issue 5's (results/compare-turn-1deg/). Keys not set here keep issue 5's ranges.
assembly_error_deg: [-1.0, 1.0]
