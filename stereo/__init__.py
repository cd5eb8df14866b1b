"""Stereo techniques on a calibrated two-camera rig, and the responses of their point clouds.

Below the synthetic tank (scenes.tank projects graycode's patterns) and the runners that will
run them as a study's stereo runs; knows no study, no scene:
- rig: StereoCalibration (from the true rig or `doe calibrate --stereo`'s file), rectify,
  triangulate into the rig (left camera) frame;
- graycode: the projector's column patterns in projection order, decoding with a validity test;
- active: active_cloud(left_frames, right_frames, rect, columns, ActiveParams) -> points;
- passive: passive_cloud(left, right, rect, PassiveParams) -> points;
- cleaning: statistical outlier removal (Open3D) then a local-surface noise filter;
- responses: stereo_responses(points, surface, mask, ...) -> StereoResponses;
- techniques: TECHNIQUES, the TECH levels a study may name (registered with doe.core.registry
  on import, so the study loader checks them without importing this package itself).
"""

from doe.core.registry import provide_techniques

from .techniques import TECHNIQUES

provide_techniques(TECHNIQUES)
