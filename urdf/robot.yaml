# quadsim robot description: the single source of truth for geometry, limits, masses and servo data.
# Read by urdf/quadruped.urdf.xacro (xacro.load_yaml), by quadsim.model.robot (Python) and by the C header
# generator (quadsim firmware regen). Units are in the key names: _mm, _deg, _g, _nm, _rad_s, _us.
# Frames: geometry is in the thesis frame (X right, Y up, Z forward, mm), see docs/spec.md, Frames and units.
#
# Provenance tags used in the comments below:
#   [thesis]    table 4.1.2 / text of the 2018 thesis (Babics, "Jaro robot keszitese")
#   [datasheet] Tower Pro SG-90 datasheet
#   [spec]      docs/spec.md, this project's statement of the robot, its frames and the thesis' errata
#   [estimate]  our estimate; the comment says how it was made

name: thesis_quadruped_2018

legs:
  # Legs always in this order: rf, rb, lf, lb.  [thesis] table 4.1.2, errata per [spec] Inverse kinematics.
  # alpha_deg: servo offsets alpha1..3 (theta = q + alpha); mount_mm: (dx, dy, dz), body centre to the
  # first servo axis at the height of the second axis; d1: axis 1 -> 2, d2: axis 2 -> 3 (femur; the text
  # once says 30 mm, the firmware table 40 mm is used), d3: axis 3 -> foot tip, d3x: sideways tip offset.
  rf: {alpha_deg: [45.0, 0.0, 45.0], mount_mm: [35.0, 21.0, 40.0], d1_mm: 18.0, d2_mm: 40.0, d3_mm: 80.0, d3x_mm: 4.0}
  rb: {alpha_deg: [135.0, 0.0, 45.0], mount_mm: [35.0, 21.0, -40.0], d1_mm: 18.0, d2_mm: 40.0, d3_mm: 80.0, d3x_mm: -4.0}
  lf: {alpha_deg: [-45.0, 0.0, 45.0], mount_mm: [-35.0, 21.0, 40.0], d1_mm: 18.0, d2_mm: 40.0, d3_mm: 80.0, d3x_mm: -4.0}
  lb: {alpha_deg: [-135.0, 0.0, 45.0], mount_mm: [-35.0, 21.0, -40.0], d1_mm: 18.0, d2_mm: 40.0, d3_mm: 80.0, d3x_mm: 4.0}

servo:
  # Servo angle q in [-90, +90] deg, q = 0 at 1.5 ms.  [spec] The robot (the thesis' "-pi..pi" is wrong).
  joint_limits_deg:
    coxa: [-90.0, 90.0]
    femur: [-90.0, 90.0]
    tibia: [-90.0, 90.0]
  pulse_min_us: 1000.0        # [datasheet] 1 ms -> -90 deg
  pulse_max_us: 2000.0        # [datasheet] 2 ms -> +90 deg
  update_hz: 50.0             # [datasheet] 50 Hz PWM frame; a command holds for 20 ms
  stall_torque_nm: 0.18       # [datasheet] 1.8 kg cm at 4.8 V
  no_load_speed_rad_s: 10.47  # [datasheet] 0.1 s / 60 deg at 4.8 V
  position_gain_per_s: 130.0  # [estimate] internal P loop bandwidth, chosen so a 60 deg step reaches 90% in ~0.1 s;
                              # the drive saturates beyond no_load_speed / gain = 4.6 deg of error, so the
                              # holding stiffness is stall torque / 4.6 deg = 2.2 N m/rad (an SG-90 sags
                              # a few degrees under load)
  derivative_time_s: 0.010    # [estimate] rate feedback of the servo IC (drive on e - T_d * omega), for a well damped step
  armature_kgm2: 1.1e-4       # [estimate] rotor ~5e-9 kg m^2 times the gear ratio squared (~150^2: ~1600 rad/s
                              # motor for 10.5 rad/s output), reflected inertia about the output shaft
  deadband_deg: 1.0           # [spec] a few microseconds, ~1 deg (datasheet dead band width 10 us is an upper bound)
  backlash_deg: 0.0           # [estimate] off by default; scenarios may set ~1-2 deg for worn gears
  mass_g: 9.0                 # [datasheet] 9 g
  body_size_mm: [22.8, 12.2, 22.7]   # [datasheet] case dimensions, used for inertia only

pwm:
  # Firmware timer for the servo PWM.  [estimate] TIM1..3 prescaled to a 1 MHz tick (thesis: 50 Hz PWM).
  timer_tick_hz: 1000000.0
  period_ticks: 20000

assembly:
  # Per-servo assembly offset (added to the commanded servo angle) and direction (+1/-1) found after
  # assembly ([thesis] 7.2: assemblyOffset, dir1..dir3). Nominal robot: perfectly assembled.
  rf: {offset_deg: [0.0, 0.0, 0.0], dir: [1, 1, 1]}
  rb: {offset_deg: [0.0, 0.0, 0.0], dir: [1, 1, 1]}
  lf: {offset_deg: [0.0, 0.0, 0.0], dir: [1, 1, 1]}
  lb: {offset_deg: [0.0, 0.0, 0.0], dir: [1, 1, 1]}

body:
  length_mm: 96.0              # [thesis] along Z (forward)
  width_mm: 86.0               # [thesis] along X (right)
  plate_thickness_mm: 3.0      # [thesis] all printed parts are 3 mm thick
  plate_spacing_mm: 34.0       # [thesis] supports are 34 mm long
  belly_below_origin_mm: 20.0  # [spec] lower plate's underside: 34/2 + 3 mm below the body origin

collision:
  # Collision shapes where they differ from the inertia boxes under masses (those stay the shapes of
  # the coxa and the tibia). No leg link but the foot touches the floor, so the leg links' shapes
  # matter for link-link contact only.
  body:
    # Both plates and what is between them, as one prism of the plates' outline, plate_spacing_mm +
    # 2 plate_thickness_mm tall: a main rectangle and, round each coxa axis, the tab that leg sits on.
    tab_radius_mm: 8.0         # [thesis] chapter 2 (Model): the legs sit on four protruding tabs and the
                               # body is 96 x 86 mm, so a tab ends 86/2 - 35 = 96/2 - 40 = 8 mm past its
                               # coxa axis (table 4.1.2 mounts), the same both ways: a round tab of 8 mm
    main_plate_mm: [70.0, 80.0]  # [estimate] the main part, width (X) x length (Z): the rectangle through
                               # the four coxa axes, the tabs standing out of its corners (the thesis
                               # gives only the overall 96 x 86 mm with the tabs)
  femur:
    # The shank: two 3 mm plates screwed into an H, straddling a motor holder and servo at each axis;
    # each plate a slot from axis to axis, rounded about both (radius plate_width_mm / 2).
    tab_gap_mm: 34.0           # [thesis] chapter 2 (Model), the shank: 34 mm between the H's two tabs
    plate_thickness_mm: 3.0    # [thesis] chapter 2 (Model): every printed part is 3 mm thick
    plate_width_mm: 12.0       # [estimate] the plate's depth in the leg's plane about its holes (2 mm
                               # screws, the servo head), as the inertia box's 12 mm
    crossbar_mm: 10.0          # [estimate] the H's bar, midway between the axes, along the leg

foot:
  radius_mm: 4.0               # [estimate] rounded tip of the 3 mm thick foot piece; the tip point of
                               # section 3 is the sphere's centre, so a standing foot's centre is 4 mm up

masses:
  # Grams. PLA at 1.24 g/cm^3 by volume of the 3 mm parts.
  base_link:
    mass_g: 157.0
    # [estimate] 2 plates 96x86x3 mm at ~60% fill (cut-outs) 36.9 g + 4 supports 34x8x3 mm 4.0 g
    # + PCB 60x50x1.6 mm FR4 and parts 15 g + 2 x 18350 Li-ion cells 44 g (22 g each, typical cell
    # datasheet) + holder 6 g + 4 coxa SG-90 36 g + wiring 10 g + screws 5 g
    box_mm: [86.0, 40.0, 96.0]   # inertia box, thesis axes X, Y, Z: plates, spacing and cells
    com_mm: [0.0, 0.0, 0.0]      # [estimate] symmetric layout
  coxa:
    mass_g: 13.3                 # [estimate] motor holder ~3.5 cm^3 PLA 4.3 g + femur SG-90 9 g
    box_mm: [18.0, 23.0, 12.0]   # along the leg (d1), up, across
  femur:
    mass_g: 4.5                  # [estimate] two H halves ~1.8 cm^3 each of PLA
    box_mm: [40.0, 12.0, 34.0]   # along the leg (d2), up, across (34 mm between the H's tabs)
  tibia:
    mass_g: 15.2                 # [estimate] motor holder 4.3 g + tibia SG-90 9 g + foot piece 80x8x3 mm 1.9 g
    box_mm: [72.0, 8.0, 12.0]    # along the leg (d3, stopping short of the foot sphere), up, across
  foot:
    mass_g: 0.5                  # [estimate] the rounded tip of the foot piece

floor:
  friction: 0.4                # [estimate] PLA on a hard floor; published PLA-on-steel/wood values ~0.3-0.5
  spinning_friction: 0.001     # [estimate] small rounded tip
  rolling_friction: 0.0001     # [estimate] rigid floor
