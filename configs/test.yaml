# The configuration the unit and end-to-end tests use: configs/default.yaml with the overrides
# below (`base:` merges this file over that one, section by section).
base: default.yaml

ingest:
  # The real AV2 sample log has poses, calibration, map and two LiDAR sweeps but no camera
  # images; the tests ingest it for the map stages, so a log without images is not an error.
  require_camera_images: false
