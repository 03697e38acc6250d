# The robots and floors the recipe is for (`quadsim validate --scenario-ranges FILE`): the default draw
# (quadsim/model/scenarios.py RANGES: mass +-20 %, servo errors +-3 deg, torque -30 %, bumps up to 3 mm),
# narrowed by the two bench checks of docs/on-the-robot.md that a builder makes before the turn:
friction: [0.3, 0.8]          # the tilt test: the robot slides off a board tilted 16.7 deg or more
com_offset_mm: [-5.0, 5.0]    # the balance test: the body's CoM within 5 mm (the whole robot's balance point within 2.5 mm) of the nominal robot's, both ways
