# The seeds of the scenario draws, and what each was used for (read by quadsim.studies.seeds).
#
# development: a draw something was chosen on (a gait, its parameters, the recommended turn, the
#   leveling and the trim of the recipe). Its pass rates flatter what was chosen on it, so they are no
#   estimate for a fresh robot: `quadsim compare`, `robustness` and `tune` say so in their summaries,
#   and `quadsim validate` refuses these seeds.
# validation: fresh draws kept for `quadsim validate` (the Makefile's `validate` and `friction-bands`
#   targets). Once a validation's result changes a choice, move its seed to development.
#
# A seed draws scenario i from its own stream (seed, i); scenario 0 is the nominal robot in every draw.
development:
  - seed: 0
    scenarios: 20
    chose:
      - the registered turns and their parameters, and the recommended one, sweep_hold (results/compare-turn, results/compare-turn-calibrated, results/compare-turn-servo-errors, results/robustness-turn)
      - the tuned gait, tuned (results/tuned-turn, differential evolution seeded 0 on scenarios 0-2)
      - trimming each robot's turn by a 360 deg calibration turn (results/compare-turn*-trimmed)
      - the servo calibration a turn needs (results/compare-turn-1deg*, results/compare-turn-2deg; benchmarks/calibration_tolerance.py)
      - leveling the feet, read to +-0.1 mm, and +-0.3 mm being as good (results/compare-turn-leveled*; benchmarks/leveling.py)
      - the experiments tried and not kept (docs/results.md), measured on its scenarios
  - seed: 5101
    scenarios: 20
    chose:
      - "the recommended turn, sweep_wide, over sweep_clearance: sweep_clearance's validation on 5101-5103 (results/validate-turn-mujoco at commit a27ef42, docs/results.md) failed on margin, falling with the CoM offset, and sweep_wide's wider stance was picked for it"
  - seed: 5102
    scenarios: 20
    chose:
      - the same choice, on the same validation (results/validate-turn-mujoco at commit a27ef42, docs/results.md)
  - seed: 5103
    scenarios: 20
    chose:
      - the same choice, on the same validation (results/validate-turn-mujoco at commit a27ef42, docs/results.md)
  - seed: 5201
    scenarios: 20
    chose:
      - "the recipe's balance test, the body's CoM within 5 mm of the nominal robot's: sweep_wide's run on floors of friction 0.3-0.8 failed on margin where the CoM was more than 6 mm off (results/study-com-offset-mujoco)"
  - seed: 5202
    scenarios: 20
    chose:
      - the same choice, on the same run (results/study-com-offset-mujoco)
  - seed: 5203
    scenarios: 20
    chose:
      - the same choice, on the same run (results/study-com-offset-mujoco)
validation:
  - seed: 5301
    scenarios: 20
    use: the validation of the recipe, gaits/recipe.yaml, on the robots and floors of gaits/scenarios_recipe.yaml (make validate)
  - seed: 5302
    scenarios: 20
    use: the validation of the recipe, gaits/recipe.yaml, on the robots and floors of gaits/scenarios_recipe.yaml (make validate)
  - seed: 5303
    scenarios: 20
    use: the validation of the recipe, gaits/recipe.yaml, on the robots and floors of gaits/scenarios_recipe.yaml (make validate)
  - seed: 5104
    scenarios: 20
    use: the recipe across bands of floor friction, where the tilt test's boundary lies (make friction-bands)
