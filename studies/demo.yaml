# The demo: on two small synthetic underwater sets of one room (its mosaic floor cleaned, in light
# turbidity; the same floor under sand, in murkier water), does colour enhancement, resolution or
# channel change how well SfM works? The reference study's four methods (OR, ACE, HIST, PCA) × 2
# pyramid levels × 2 channels × 2 sets, PCA only as its own band: 28 runs, about three minutes on
# 2 cores. Built-in data, nothing to download.
name: demo
output: ../runs/demo
seed: 1
sets:
  clean: {description: "cleaned mosaic floor, aerial strips, T1 water",
          synthetic: {preset: aerial_clean, images: 10, size: 800x600, turbidity: T1, seed: 1}}
  sand: {description: "sand-covered floor, aerial strips, T2 water",
         synthetic: {preset: aerial_sand, images: 10, size: 800x600, turbidity: T2, seed: 1}}
factors:
  EN: [OR, ACE, HIST, PCA]
  PYR: [1, 2]
  CH: [RGB, G]
  SET: [clean, sand]
constraints:
  - {when: {EN: PCA}, then: {CH: [RGB]}, reason: "PCA gives a single band"}
analyses:
  - name: main
    description: "all sets; PCA excluded so that the design is complete"
    exclude: {EN: [PCA]}
    factors: [EN, PYR, CH, SET]
    model: 2
  - name: rgb
    description: "CH=RGB only, which brings PCA in"
    where: {CH: [RGB]}
    factors: [EN, PYR, SET]
    model: 2
  - name: oriented-binomial
    description: "as main, the oriented cameras as counts (registered of all images): a logistic model, quasi-binomial if overdispersed"
    exclude: {EN: [PCA]}
    factors: [EN, PYR, CH, SET]
    responses: [pct_oriented]
    family: auto
    model: linear
  - name: sets-random
    description: "as main, the image set a random block: conclusions generalise to new sets"
    exclude: {EN: [PCA]}
    factors: [EN, PYR, CH]
    random: [SET]
    model: 2
selection:
  analysis: main
  cost: wall_time_s
