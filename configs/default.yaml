# tbvgen default configuration. Every stage reads this file (or the one given with --config).
# Each stage's outputs depend only on the sections it names in its manifest record, so changing
# a value re-runs exactly the stages that read it. Units are in the key names.

ingest:
  # A frame is kept when the ego has moved strictly more than this (2-D, Euclidean) since the
  # last kept frame (TbV reference: 5 m).
  frame_spacing_m: 5.0
  # Nearest image per camera for each LiDAR sweep: accepted when |dt| <= this (AV2: 25 ms).
  camera_sync_tolerance_ms: 25.0
  # Poses are looked up by exact timestamp; when none matches, interpolate (slerp + linear)
  # between the neighbouring poses if they are at most this far apart, else the sweep is unusable.
  pose_interpolation_max_gap_ms: 50.0
  # Warm-up casts before the first frame may render (TbV: 10 casts, each after > 0.5 m motion).
  warmup_casts: 10
  warmup_min_motion_m: 0.5
  # Cameras a sweep must have images for to be usable (TbV: the 7 ring cameras).
  required_cameras: [ring_rear_left, ring_side_left, ring_front_left, ring_front_center,
                     ring_front_right, ring_side_right, ring_rear_right]
  # false: a log with no camera images is ingested with an empty frame list and a warning
  # (map-only processing); true: such a log is an error.
  require_camera_images: true

bev:
  # The BEV canvas shared by the orthoimage, the map raster, the accuracy check and previews.
  # North-up in city axes; centre pixel (half_extent_px, half_extent_px) sits on the ego position
  # snapped to the resolution grid (see docs/architecture.md, "The BEV canvas").
  resolution_m_per_px: 0.02
  half_extent_m: 20.0

groundmesh:
  # Mesh cells (m) and the l-infinity neighbourhood of every frame (and warm-up cast) it covers.
  cell_m: 1.0
  frame_neighbourhood_m: 25.0
  # Draco position quantisation bits; the stage checks the decoded error stays below max_error_m.
  draco_position_bits: 20
  max_error_m: 0.005

ortho:
  # raycast: forward casting of camera pixels onto the mesh (the TbV method);
  # inverse: every BEV pixel's ground point projected into the buffered images (dense).
  mode: raycast
  ring_buffer_per_camera: 10
  max_range_m: 25.0
  ground_filter_threshold_m: 0.3
  hole_fill_max_px: 8
  output_format: jpg
  jpeg_quality: 90

rasterize:
  # false = pixel-aligned with the orthoimage (default); true = the reference's map window
  # origin trunc(e) - 20 m, offset by frac(e) from the sensor image (for comparison only).
  reference_window_offset: false
  line_width_px: 6
  double_line_width_px: 12
  double_line_offset_m: 0.152
  dash_length_m: 1.0
  dash_gap_m: 1.0
  crosswalk_stripe_m: 0.5
  stop_line_width_m: 0.5
  draw_stop_lines: true

perturb:
  fringe_m: 15.0
  walk_length: 3
  bike_lane_walk_length: 5
  max_attempts: 100
  crosswalk_intersection_weight: 0.9
  crosswalk_other_weight: 0.2
  crosswalk_centerline_points: 50
  crosswalk_width_mean_m: 3.5
  crosswalk_width_sigma_m: 1.0
  crosswalk_width_min_m: 2.0
  crosswalk_width_max_m: 4.0
  crosswalk_max_iou: 0.05
  # split_lane (the paper: two half-width lanes) or reference_overlay (the reference code).
  bike_lane_style: split_lane
  # The paper allows implicit markings as structure-change candidates; the reference does not.
  structure_change_allows_implicit: true

shard:
  max_samples_per_shard: 1000
  max_bytes_per_shard: 1000000000
  prefix: tbv
