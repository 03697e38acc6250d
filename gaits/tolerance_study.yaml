# Variants of results/compare-turn-1deg/ and results/compare-turn-2deg/ (and the 1 deg draw trimmed):
# how well the servos must be calibrated, between the calibrated draw (+-0.5 deg) and issue 5's (+-3
# deg), for the best registered turn on issue 5's draw and the best on the calibrated one.
include: [sweep_rest, sweep_hold]
