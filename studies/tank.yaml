# Stereo in a turbid tank: a fixed rig (two cameras 620 mm apart, converging on an object at about
# 1 m, a 256-column projector between them, flat ports) photographs four objects in air and in
# water with clay dissolved step by step. Two ways to find correspondences: passive dense matching
# on the image pair, and active gray-code structured light. Which technique, and which colour
# channel, holds up as the water gets murkier? Built-in data: the synthetic tank renders every
# set (320×240 px) with its exact surface as ground truth; 192 runs, about 10 minutes on 2 cores.
name: tank
output: ../runs/tank
seed: 1
sets:
  amphora: {description: "painted terracotta amphora, 360 mm high: strong texture",
            synthetic: {preset: tank_amphora, size: 320x240, seed: 1}}
  mask: {description: "dark, low-texture mask, 260 mm high: little for a correlation window",
         synthetic: {preset: tank_mask, size: 320x240, seed: 1}}
  plane: {description: "accuracy sample: A3 sheet, matte white, turned 20°",
          synthetic: {preset: tank_plane, size: 320x240, seed: 1}}
  cylinder: {description: "accuracy sample: cylinder of radius 150 mm, matte white",
             synthetic: {preset: tank_cylinder, size: 320x240, seed: 1}}
factors:
  TECH: [PASSIVE, ACTIVE]
  # mg/l of clay in the water; air: the rig out of the tank (the water's own refraction and
  # the flat ports' longer focal length are gone too)
  CLAY: [air, 0, 5, 10, 15, 20]
  CH: [RGB, R, G, B]
  SET: [amphora, mask, plane, cylinder]
analyses:
  - name: objects
    description: "the two objects: density, outliers, coverage and accuracy against the true surface"
    where: {SET: [amphora, mask]}
    factors: [TECH, CLAY, CH, SET]
    model: 2
  - name: samples
    description: "the accuracy samples: the same, and the residual about the best-fit plane or cylinder"
    where: {SET: [plane, cylinder]}
    factors: [TECH, CLAY, CH, SET]
    responses: [points_per_100px, deleted_pct, coverage_pct, error_abs_mm, fit_rms_mm]
    model: 2
selection:
  # the water is a condition the rig meets and the object a block: TECH and CH are chosen,
  # over all the water, for all the objects and for each one
  per: SET
  goals:
    coverage_pct: {goal: max, weight: 2}
    error_abs_mm: {goal: min, weight: 2}
    points_per_100px: {goal: max}
    deleted_pct: {goal: min}
