# The reference design: which of OR, HIST, ACE and PCA, at which pyramid level and colour channel,
# lets SfM orient the most cameras on seven underwater image sets of a submerged villa
# (after the Baiae study). Synthetic stand-ins for the seven sets; 273 runs, about 45 minutes on
# 2 cores.
name: baiae
output: ../runs/baiae
seed: 1
replicates: 1
sets:
  s1: {description: "aerial over a sand-covered floor, camera A, auto white balance",
       synthetic: {preset: aerial_sand, size: 1200x900, turbidity: T2, seed: 11}}
  s2: {description: "the same area after cleaning: textured floor, camera A",
       synthetic: {preset: aerial_clean, size: 1200x900, turbidity: T2, seed: 12}}
  s3: {description: "close-range aerial, high overlap, good visibility, camera A",
       synthetic: {preset: close_range, size: 1200x900, turbidity: T1, seed: 13}}
  s4: {description: "outer walls, camera B, custom white balance",
       synthetic: {preset: wall_camera_b_1, size: 1200x900, turbidity: T2, seed: 14}}
  s5: {description: "outer walls (second pass), camera B, custom white balance",
       synthetic: {preset: wall_camera_b_2, size: 1200x900, turbidity: T3, seed: 15}}
  s6: {description: "far oblique views of a whole area, open water behind, camera A",
       synthetic: {preset: far_oblique, size: 1200x900, turbidity: T2, seed: 16}}
  s7: {description: "oblique pass along a wall, camera A",
       synthetic: {preset: wall_oblique, size: 1200x900, turbidity: T2, seed: 17}}
factors:
  EN: [OR, HIST, ACE, PCA]
  PYR: [1, 2, 3]
  CH: [RGB, R, G, B]
  SET: [s1, s2, s3, s4, s5, s6, s7]
constraints:
  - {when: {EN: PCA}, then: {CH: [RGB]}, reason: "PCA gives a single band: its only channel"}
analyses:
  - name: main
    description: "sets 1, 2, 3, 6, 7 (camera A, auto white balance); PCA excluded"
    where: {SET: [s1, s2, s3, s6, s7]}
    exclude: {EN: [PCA]}
    factors: [EN, PYR, CH, SET]
    model: 3
  - {name: set-s1, where: {SET: [s1]}, exclude: {EN: [PCA]}, factors: [EN, PYR, CH], model: 2}
  - {name: set-s2, where: {SET: [s2]}, exclude: {EN: [PCA]}, factors: [EN, PYR, CH], model: 2}
  - {name: set-s3, where: {SET: [s3]}, exclude: {EN: [PCA]}, factors: [EN, PYR, CH], model: 2}
  - {name: set-s4, where: {SET: [s4]}, exclude: {EN: [PCA]}, factors: [EN, PYR, CH], model: 2}
  - {name: set-s5, where: {SET: [s5]}, exclude: {EN: [PCA]}, factors: [EN, PYR, CH], model: 2}
  - {name: set-s6, where: {SET: [s6]}, exclude: {EN: [PCA]}, factors: [EN, PYR, CH], model: 2}
  - {name: set-s7, where: {SET: [s7]}, exclude: {EN: [PCA]}, factors: [EN, PYR, CH], model: 2}
  - name: rgb
    description: "CH=RGB only, so that PCA (a single band) can be compared with the others"
    where: {CH: [RGB], SET: [s1, s2, s3, s6, s7]}
    factors: [EN, PYR, SET]
    model: 2
  - name: camera-b
    description: "sets 4 and 5 (camera B, custom white balance), analysed apart"
    where: {SET: [s4, s5]}
    exclude: {EN: [PCA]}
    factors: [EN, PYR, CH, SET]
    model: 3
  - name: oriented-binomial
    description: "as main, the oriented cameras as counts (registered of all images): a logistic model, quasi-binomial if overdispersed"
    where: {SET: [s1, s2, s3, s6, s7]}
    exclude: {EN: [PCA]}
    factors: [EN, PYR, CH, SET]
    responses: [pct_oriented]
    family: auto
    model: 2
  - name: sets-random
    description: "as main, the five sets a random block: conclusions generalise to new sets"
    where: {SET: [s1, s2, s3, s6, s7]}
    exclude: {EN: [PCA]}
    factors: [EN, PYR, CH]
    random: [SET]
    model: 2
selection:
  analysis: main
  goals:
    pct_oriented: {goal: max, weight: 2}
    pct_matched: {goal: max}
    mean_features: {goal: max}
    reproj_error_fullres_px: {goal: min}
  cost: wall_time_s
reconstruction:
  config: best
  sets: all
  dense: auto
