# Scenario ranges for a robot whose servos are calibrated to +-2 deg (`quadsim compare --scenario-ranges
# FILE`): issue 5's draw, except that every servo's residual assembly error, left after the firmware's
# per-servo offsets (SPEC 5), is within +-2 deg instead of +-3 deg; between the calibrated draw
# (+-0.5 deg) and issue 5's (results/compare-turn-2deg/). Keys not set here keep issue 5's ranges.
assembly_error_deg: [-2.0, 2.0]
