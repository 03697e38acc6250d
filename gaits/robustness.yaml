# Variants of the committed robustness study (`quadsim robustness`, results/robustness-turn/): the
# tuned turn, the rotation-wave turn, and the classic creep fix for contrast. Registered variants, by name.
include: [tuned, wave_turn, body_shift]
