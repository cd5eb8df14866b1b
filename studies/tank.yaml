# Stereo in a turbid tank: a fixed rig (two cameras 620 mm apart, converging on an object at about
# 1 m, a 256-column projector between them, flat ports) photographs four objects in air and in
# water with clay dissolved step by step. Two ways to find correspondences: passive dense matching
# on the image pair, and active gray-code structured light. Which technique, and which colour
# channel, holds up as the water gets murkier? Built-in data: the synthetic tank renders every
# set (320×240 px) with its exact surface as ground truth. And does it matter whether the rig was
# calibrated in the water or in air? 232 runs, 3-6 minutes on 2 cores.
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
  # which calibration the runs triangulate with: made through the water (medium), or made in air
  # and used in the water unchanged (behind flat ports the focal lengths are then too short)
  CALIB: [{medium: {synthetic: {calibration: medium}}}, {air: {synthetic: {calibration: air}}}]
constraints:
  - {when: {CLAY: air}, then: {CALIB: [medium]}, reason: "out of the water the medium is air"}
  - {when: {CALIB: air}, then: {CH: [RGB]}, reason: "the calibration question, asked in one channel"}
analyses:
  # a run that keeps no point has no error and no share deleted: active keeps none at 20 mg/l
  # (nor on the mask at 15), so the accuracy analyses leave 20 mg/l out, which keeps every
  # two-way cell of their models filled
  - name: objects
    description: "the two objects: how dense and how complete the cloud is, in every water"
    where: {SET: [amphora, mask], CALIB: [medium]}
    factors: [TECH, CLAY, CH, SET]
    responses: [points_per_100px, coverage_pct]
    model: 2
  - name: objects-accuracy
    description: "the two objects: outliers removed and accuracy against the true surface, up to 15 mg/l"
    where: {SET: [amphora, mask], CALIB: [medium]}
    exclude: {CLAY: ["20"]}
    factors: [TECH, CLAY, CH, SET]
    responses: [deleted_pct, error_abs_mm, error_sd_mm]
    model: 2
  - name: samples
    description: "the accuracy samples up to 15 mg/l: also the residual about the best-fit plane or cylinder"
    where: {SET: [plane, cylinder], CALIB: [medium]}
    exclude: {CLAY: ["20"]}
    factors: [TECH, CLAY, CH, SET]
    responses: [points_per_100px, coverage_pct, deleted_pct, error_abs_mm, fit_rms_mm]
    model: 2
  - name: calibration
    description: "calibrated through the water or in air, used in the water (CH = RGB, up to 15 mg/l)"
    where: {CH: [RGB]}
    exclude: {CLAY: [air, "20"]}
    factors: [TECH, CLAY, CALIB, SET]
    responses: [error_abs_mm, error_mean_mm, coverage_pct]
    model: 2
selection:
  # the water is a condition the rig meets and the object a block: TECH and CH are chosen,
  # over all the water, on the objects' runs calibrated in the medium, for both objects and
  # for each set
  analysis: objects
  per: SET
  goals:
    coverage_pct: {goal: max, weight: 2}
    error_abs_mm: {goal: min, weight: 2}
    points_per_100px: {goal: max}
    deleted_pct: {goal: min}
