# Scenario ranges for a calibrated robot (`quadsim compare/tune --scenario-ranges FILE`): the
# default draw, except that every servo's residual assembly error, left after the firmware's per-servo
# offsets (docs/spec.md, Servo calibration), is within +-0.5 deg instead of +-3 deg. Keys not set here keep the default ranges
# (quadsim/model/scenarios.py RANGES).
assembly_error_deg: [-0.5, 0.5]
