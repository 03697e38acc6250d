# The recommended sweep turn against the one that keeps its legs off the body (docs/results.md, "Link-link
# contact"), with link-link contact simulated: `quadsim compare gaits/self_collision_study.yaml --gait turn
# --amount 360 --scenarios 4 --thresholds gaits/turn_pass.yaml --out results/compare-turn-self-collision`.
include: [sweep_hold, sweep_clearance]
