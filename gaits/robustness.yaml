# Variants of the committed robustness study (`quadsim robustness`, results/robustness-turn/): the
# tuned turn, the rotation-wave turn (as it was, and with vertical step ends), the steep-stepping sweep
# turn (as it is, with merged sweep ends, with those and its turn trimmed, resting on its last
# tripod, and setting each foot down a tick early), and the classic creep fix for contrast. Registered
# variants, by name.
include: [tuned, wave_turn, wave_lift, sweep_steep, sweep_merged, sweep_trim, sweep_rest, sweep_hold, body_shift]
