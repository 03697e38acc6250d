# Registered gait variants: parameter overrides over gaits/default.yaml (docs/spec.md, Gaits).
# `quadsim run/report --variant NAME` picks one; `quadsim compare gaits/variants.yaml` ranks them all.
# A variants file for `quadsim compare` has this shape and may also `include:` registered variants
# by name and define `grids:` (see quadsim/studies/batch.py).
# A variant may start from one registered above it (`base: NAME`) and give only what it changes.
# `quadsim variants` lists them; recommended_turn names the turn the project recommends.
recommended_turn: sweep_wide
variants:
  thesis:
    description: the thesis' WalkScript as written (no body shift, 45 deg per turn cycle, RB RF LF LB)
    params: {}
  body_shift:
    description: before each lift, move the body up to 15 mm towards the next support triangle's incentre
    params: {body_shift_mm: 15.0}
  margin_shift:
    description: >-
      before each lift, shift the body towards the next support triangle's incentre, at most 15 mm, but
      only as far as it takes to put the centre 15 mm inside it (none when it already is)
    params: {body_shift_mm: 15.0, body_shift_to_margin: true}
  diagonal_order:
    description: turn legs in diagonal order (RB LF RF LB) instead of around the body
    params: {turn_leg_order: [rb, lf, rf, lb]}
  small_turn:
    description: at most 22.5 deg per turn cycle instead of 45
    params: {max_turn_at_once_deg: 22.5}
  sag_compensated:
    description: the thesis' gait with each stance leg commanded past its planned sag (quadsim/model/sag.py)
    params: {sag_compensation: 1.0}
  tuned:
    description: found by `quadsim tune turn` (body shift, sag compensation, slower and smaller steps)
    params_from: results/tuned-turn/tuned.yaml
  wave_turn:
    description: >-
      rotation-wave turn (the body turns a quarter cycle after each leg step, so the staggered feet hold
      the centre inside; the body shifts at the first and last lift, and where a short turn's stagger
      leaves the centre less than 20 mm inside), coxa deadband compensation,
      sag compensation, 45 deg per cycle, slower steps; found by hand on the calibrated scenarios
    params: {turn_wave: true, deadband_compensation: 1.0, body_shift_mm: 20.0, leg_x_pos_mm: 85.0,
             leg_z_retracted_mm: 60.0, belly_y_mm: 48.0, sag_compensation: 1.17, speed_steps_per_s: 0.668,
             leg_lift_mm: 19.0}
  wave_lift:
    description: >-
      wave_turn with steps that rise and land vertically over their first and last 15 % (so a foot that
      meets the floor early, where servo errors put it lower than planned, is not dragged), less coxa
      deadband compensation (those steps drag less, so 1.0 over-turns) and a 23 mm first and last shift
      (a straight walk's shifts stop at reach); found on the calibrated scenarios
    params: {turn_wave: true, deadband_compensation: 0.75, body_shift_mm: 23.0, leg_x_pos_mm: 85.0,
             leg_z_retracted_mm: 60.0, belly_y_mm: 48.0, sag_compensation: 1.17, speed_steps_per_s: 0.668,
             leg_lift_mm: 19.0, swing_vertical_fraction: 0.15}
  sweep_turn:
    description: >-
      the sweep turn: the rotation wave round the body and back, its stagger alone holding the centre
      25 mm inside every support triangle with the body still (no shift), the body turning half a
      cycle's 20 deg after each sweep, and the robot resting in that stagger (off both diagonals)
      instead of the square; wave_lift's stance, speed, sag compensation and step ends, no coxa
      deadband compensation (its body turns stand on four feet, so 0.75 over-turned by 9 deg)
    params: {turn_sweep_margin_mm: 25.0, max_turn_at_once_deg: 20.0, body_shift_mm: 15.0, leg_x_pos_mm: 85.0,
             leg_z_retracted_mm: 60.0, belly_y_mm: 48.0, sag_compensation: 1.17, speed_steps_per_s: 0.668,
             leg_lift_mm: 19.0, swing_vertical_fraction: 0.15}
  sweep_steep:
    description: >-
      sweep_turn with steps that leave and meet the floor more steeply (swing_lift_exponent 4: the foot
      rises (1 - |2s - 1|^4) x leg_lift_mm at progress s instead of the parabola), so a loaded foot grazes
      the floor for fewer ticks while its load moves onto the other legs, where most of the sweep's slip
      was (found on 60 deg turns of servo-error scenarios 1-4, 6 and 7), and turns planned 1.4 % short
      (turn_scale 0.986), because its steps' slip over-turned the nominal robot by 5.0 deg in 360
    base: sweep_turn
    params: {swing_lift_exponent: 4.0, turn_scale: 0.986}
  sweep_merged:
    description: >-
      sweep_steep with each body turn made while the leg that ends one sweep and starts the next is in
      the air, in one step from its place before the turn to its landing after it: no four-foot body
      turns, and 6 leg steps a cycle instead of 8 and 2 body turns
    base: sweep_steep
    params: {turn_sweep_merge_ends: true}
  sweep_trim:
    description: >-
      sweep_merged with its turn planned 0.4 % shorter (turn_scale 0.982, where sweep_merged keeps
      sweep_steep's 0.986): with the merged ends the nominal robot under-turns by 2.5 deg in 360 and
      servos at 0.71 of their torque over-turn it by 6.4 (the robustness study's torque draws), and 0.982
      centres that spread in the 10 deg yaw window
    base: sweep_merged
    params: {turn_scale: 0.982}
  sweep_rest:
    description: >-
      sweep_trim resting on the last tripod: a turn's last step ends with its foot held 8 mm up
      (turn_rest_hover_mm), so the robot stands on the three feet whose loads it planned instead of on
      four feet of unequal length, where a barely loaded foot slid 0.8-2.9 mm under the servo errors;
      the next command sets the foot down first. Nothing else differs, sweep_trim's turn_scale included
    base: sweep_trim
    params: {turn_rest_hover_mm: 8.0}
  sweep_clear:
    description: >-
      sweep_rest turning its body only while the stepping foot is clear of the floor
      (turn_body_while_clear: over the middle 70 % of each turning step, not while the foot rises or
      lowers where a servo error may put it on the floor), with turn_scale 1.002, where the later body
      turn makes the nominal robot turn 355.5 deg at 1.001 and 349.0 at sweep_rest's 0.982
    base: sweep_rest
    params: {turn_body_while_clear: true, turn_scale: 1.002}
  sweep_hold:
    description: >-
      sweep_rest with each leg step done one control tick early (swing_hold_fraction 0.014, 21 ms at
      its 0.668 steps/s): the foot then stands at its target, so the servos, lagging about a tick, have
      set it down before the next foot lifts, and the robot no longer rocks onto the diagonal of the
      other two feet as one foot lands and the next lifts in the same tick
    base: sweep_rest
    params: {swing_hold_fraction: 0.014}
  sweep_clearance:
    description: >-
      sweep_hold with a 20 mm stagger instead of 25 (turn_sweep_margin_mm) and 15 deg a cycle instead of
      20 (max_turn_at_once_deg), so that the right femurs, which swing in over the body's side as the
      sweep turns the feet round, stay clear of it: in sweep_hold's 360 deg turn the RF femur's plate
      went 2.0 mm into the body at every sweep and the RB femur's 3.6 mm at the rest (without link-link
      contact simulated), and with it they rub the body and the turn falls short; here the least
      clearance is 2.1 mm (RB femur and body). Its turns take a quarter longer
    base: sweep_hold
    params: {turn_sweep_margin_mm: 20.0, max_turn_at_once_deg: 15.0}
  sweep_wide:
    description: >-
      sweep_hold on a 95 x 70 mm stance (feet 95 mm out, front feet 70 mm forward when retracted,
      instead of 85 x 60) with 15 deg a cycle instead of 20 (max_turn_at_once_deg), its 25 mm stagger
      kept: the right femurs stay 1.8 mm clear of the body, as in sweep_clearance, but the centre stays
      21.3 mm inside every support triangle on the nominal robot (sweep_clearance: 16.7), so a robot
      whose CoM is up to 10 mm off still keeps 15 (least margins of 60 MuJoCo robots with sweep_clearance:
      7.6-16.7 mm, falling with the CoM offset). Its turns take a quarter longer than sweep_hold's
    base: sweep_hold
    params: {leg_x_pos_mm: 95.0, leg_z_retracted_mm: 70.0, max_turn_at_once_deg: 15.0}
