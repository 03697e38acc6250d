# A sweep turn whose body turns happen while the end leg is in the air (turn_sweep_merge_ends), not yet
# registered: `quadsim compare gaits/sweep_merged.yaml ...` or `quadsim report turn --variants
# gaits/sweep_merged.yaml --variant sweep_merged ...`. See docs/results.md, "Merged sweep ends".
include: [sweep_steep]
variants:
  sweep_merged:
    description: >-
      sweep_steep with each body turn made while the leg that ends one sweep and starts the next is in
      the air, in one step from its place before the turn to its landing after it: no four-foot body
      turns, and 6 leg steps a cycle instead of 8 and 2 body turns
    base: sweep_steep
    params: {turn_sweep_merge_ends: true}
