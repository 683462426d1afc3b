# tbvgen default configuration. Every stage reads this file (or the one given with --config).
# Each stage's outputs depend only on the sections it names in its manifest record, so changing
# a value re-runs exactly the stages that read it. Units are in the key names.

# The views the corpus is made of: bev (orthoimage + map raster: groundmesh, ortho, rasterize,
# perturb), egoview (the front-centre camera + the map in its perspective: egoview) or both.
# `make corpus` runs only the stages the viewpoint needs; tbv-shard packs only its views.
viewpoint: both

ingest:
  # A frame is kept when the ego has moved strictly more than this (2-D, Euclidean) since the
  # last kept frame (TbV reference: 5 m).
  frame_spacing_m: 5.0
  # Nearest image per camera for each LiDAR sweep: accepted when |dt| <= this (AV2: 25 ms).
  camera_sync_tolerance_ms: 25.0
  # Poses are looked up by exact timestamp; when none matches, interpolate (slerp + linear)
  # between the neighbouring poses if they are at most this far apart (flagged "interpolated"
  # in log.json); beyond that the sweep (or image) has no pose and cannot be used.
  pose_interpolation_max_gap_ms: 50.0
  # Warm-up casts (docs/method.md §4.8): non-frame sweeps are ray-cast while fewer than
  # warmup_casts casts (frames included) have been done, each after strictly more than
  # warmup_min_motion_m of 2-D motion since the last cast (TbV: 10 and 0.5 m).
  warmup_casts: 10
  warmup_min_motion_m: 0.5
  # The cameras the corpus uses, and that a sweep must have images for to be usable (TbV: the 7
  # ring cameras). Each must be calibrated, and when the log has camera folders each must have its
  # folder. Other camera folders (AV2's stereo pair) are ignored with a warning.
  required_cameras: [ring_rear_left, ring_side_left, ring_front_left, ring_front_center,
                     ring_front_right, ring_side_right, ring_rear_right]
  # true: a log without sensors/cameras/<camera>/ folders is an error ("no camera folders").
  # false: such a log is ingested with cameras_present: false in log.json and frames selected
  # from poses alone (every sweep with a pose counts as usable), so the map stages can run on
  # map-and-pose-only logs such as the real AV2 sample. A log that has images is treated the
  # same either way.
  require_camera_images: true
  # The official TbV evaluation frames ({"frames": {log_id: [LiDAR timestamps]}}: 1,043 logs,
  # 54,214 frames), relative to this config file's folder (else the shipped configs/); "" = none.
  official_frames: tbv_eval_timestamps.json
  # official: a log listed there gets exactly its official frames (each must be a sweep of the
  # log with a pose, else the log fails naming the timestamp); warm-up casts are scheduled around
  # them. Unlisted logs get computed frames. computed: frames by frame_spacing_m for every log;
  # for a listed log the ingest record says how many differ (frames_differing_from_official).
  frames: official

images:
  # Every camera image ortho and egoview use is checked in full before use: a JPEG, of the
  # calibrated size (ortho also takes a uniform rescale of it), whose whole data decodes with no
  # libjpeg-turbo warning (a truncated file, bad Huffman data, a missing end marker are errors).
  # An image that fails:
  #   fail_log  fails the log with one line naming the file and the problem (default: a damaged
  #             image nearly always means a damaged copy of the log, and dropping images silently
  #             would change the orthoimages and the sample count without anyone noticing);
  #   skip      leaves the image out (ortho casts the other cameras, egoview skips that frame),
  #             counted in the stage record's summary as images_bad / bad_images — never packed.
  bad_image: fail_log

bev:
  # The BEV canvas shared by the orthoimage, the map raster, the accuracy check and previews.
  # North-up in city axes; centre pixel (half_extent_px, half_extent_px) sits on the ego position
  # snapped to the resolution grid (render/bev_canvas.h; docs/stages/rasterize.md, "The canvas").
  resolution_m_per_px: 0.02
  half_extent_m: 20.0

groundmesh:
  # Mesh cells (m): the lattice is aligned to integer multiples of cell_m in city metres.
  cell_m: 1.0
  # Half side (m) of the city-axis-aligned square around every frame and warm-up cast (and the
  # pose of each image cast with them) that the mesh covers (TbV: 25 m, but ego-aligned). Must
  # be >= bev.half_extent_m so the BEV crop is always covered.
  frame_neighbourhood_m: 25.0
  # Where the raster's known ground ends: extend (a mesh corner whose bilinear height is unknown
  # takes the mean of the known raster cells within cell_m + half a raster cell, so every cell
  # overlapping known ground is meshed and can be observed) or drop (the reference: cells with
  # an unknown corner are left out, losing up to one cell of known ground along every edge).
  edge: extend
  # Draco position quantisation bits over the mesh's bounding box, 1..30; 0 = the fewest bits
  # whose worst vertex quantisation error (sqrt(3) half steps) is <= max_error_m / 2 for this
  # mesh's extent (15 bits up to a 94 m box, 16 up to 189 m, 19 up to 1.5 km). Either way the
  # stage decodes the file and fails unless every vertex is within max_error_m (Euclidean).
  draco_position_bits: 0
  max_error_m: 0.005
  # edgebreaker (small; Draco renumbers vertices and faces, readers restore the canonical order
  # with ortho::load_ground_mesh) or sequential (keeps order, ~8x larger: raw indices).
  draco_method: edgebreaker
  # Draco speed options, 0 (smallest file) .. 10 (fastest). One mesh per log, encoded in a few
  # ms at any speed, so the default takes the smallest file (speed 5 is ~20% larger).
  draco_encoding_speed: 0
  draco_decoding_speed: 0

ortho:
  # raycast: forward casting of every unmasked camera pixel centre onto the ground mesh (the TbV
  # method; nearest front-facing hit, each image cast once when it enters the ring buffer);
  # inverse: every BEV pixel's ground point projected into the buffered images (bilinear,
  # Embree occlusion test, 64x64 tile culling). docs/stages/ortho.md.
  mode: raycast
  # Images kept per camera (TbV: 10, i.e. <= 70 images); frames use only past and present casts.
  ring_buffer_per_camera: 10
  # Casting range, Euclidean from the camera centre to the ground point: crop = every point of
  # the frame's crop is in range: sqrt(2) * bev.half_extent_m + 5 m (33.3 m at 20 m; the 5 m
  # cover the camera's offset from the ego, its height, the image's 25 ms from the sweep and
  # relief), so the crop's corners (28.3 m from the ego) are observed; none = no cut, the ground
  # mesh bounds the rays (the reference: no t test, its +-25 m mesh is the only limit); or a
  # number of metres (25 was the old default, which left the corners beyond 25 m unobserved).
  # docs/stages/ortho.md "Casting range", docs/parity.md.
  max_range_m: crop
  # Hits closer than this to the camera centre (and all behind it) are impossible (ray tnear).
  min_range_m: 0.01
  # The AV2 "is ground" filter against the 0.3 m ground raster: keep |z - h| <= threshold or z < h.
  ground_filter: true
  ground_filter_threshold_m: 0.3
  # How gaps are filled (valid mask 128; never-observed pixels stay 0): closing = holes inside
  # the observed region narrower than about 2 x hole_fill_max_px are grown from their rim;
  # linear_triangulation = the reference: linear interpolation over the Delaunay triangulation
  # of the observed pixels, everywhere inside their convex hull (smears across large gaps, and
  # costs ~seconds per frame). docs/stages/ortho.md "Hole filling".
  fill: closing
  # closing: the fill limit in px; 0 = no filling.
  hole_fill_max_px: 8
  # jpg: <ts>.sensor.jpg at jpeg_quality (4:2:0); png: lossless <ts>.sensor.png. Readers find
  # the file through the stage's record (core/stage_outputs.h), whichever it is. The reference
  # writes JPEG at OpenCV's default quality, 95.
  output_format: jpg
  jpeg_quality: 90
  # libjpeg-turbo DCT scaling of the camera JPEGs: 0 = auto per camera (the largest 1/s whose
  # pixel still resolves the BEV lattice at max_range_m: s * max_range / f <= resolution; at TbV
  # sizes and 2 cm this is full resolution for all cameras), or a fixed 1, 2, 4, 8.
  decode_scale: 0
  # Ego-body mask polygons <camera>.json (TbV defaults), relative to this config file's folder;
  # "" = no masks.
  mask_dir: masks
  # inverse mode: the occlusion ray to a ground point stops this short of it (m).
  occlusion_epsilon_m: 0.01

rasterize:
  # The BEV map raster (docs/stages/rasterize.md). Lengths are metres; the canvas resolution
  # (bev.resolution_m_per_px) turns them into pixels (0.12 m = 6 px at 2 cm).
  # false = pixel-aligned with the orthoimage (default); true = the reference's map window
  # origin trunc(e) - 20 m, offset by frac(e) from the sensor image (for comparison only).
  reference_window_offset: false
  # The order entities are drawn in (later wins where they overlap: shared boundaries drawn by
  # both lanes, overlapping crosswalks) and perturbation candidates are listed in: id (sorted
  # ids, independent of how the file lists them) or file (the map file's order, as the
  # reference iterates). Read by tbv-rasterize and tbv-perturb.
  entity_order: id
  line_width_m: 0.12          # single lines (TbV: 6 px)
  double_line_width_m: 0.24   # each line of a double mark (TbV: 12 px)
  double_line_offset_m: 0.152 # each line of a double mark this far left/right (TbV: 7.6 px)
  dash_length_m: 1.0          # painted dash, round caps included
  dash_gap_m: 1.0             # pattern stretched to a whole number of pieces per lane segment
  crosswalk_stripe_m: 0.5     # nominal stripe length: ceil(L / 0.5) points, gray first
  stop_line_width_m: 0.5      # TbV: 25 px
  draw_stop_lines: true       # white line at the start of every intersection lane (BEV only)
  boundary_samples: 100       # boundaries resampled by arc length before styling (TbV: 100)
  anti_alias: true            # exact-area anti-aliasing; false = hard 8-connected edges

perturb:
  # The six synthetic negatives of every frame (docs/method.md §7, docs/stages/perturb.md).
  # Non-fringe radius (m, l-inf): a lane or marking is a candidate when one of its 50 arc-length
  # samples lies strictly within this of the ego; crosswalks within it can be deleted, and an
  # inserted crosswalk's waypoint (or a neighbour of it) must lie within it (TbV: 20 - 5 = 15 m).
  # Must not exceed bev.half_extent_m (the local map's lane range).
  fringe_m: 15.0
  # Successor walks: lanes per marking change, and per bike lane (TbV: 3 and 5).
  walk_length: 3
  bike_lane_walk_length: 5
  # Every change type gives up after this many candidate draws and writes an "impossible"
  # sidecar (the reference retries crosswalk insertion forever).
  max_attempts: 100
  # Insert crosswalk: lane sampling weights (intersection lanes vs others, ratio 4.5), the
  # waypoints per centreline (k is uniform in 1..points-2), the width clip(N(mean, sigma), min, max)
  # in metres, and the largest IoU allowed against any crosswalk of the log.
  crosswalk_intersection_weight: 0.9
  crosswalk_other_weight: 0.2
  crosswalk_centerline_points: 50
  crosswalk_width_mean_m: 3.5
  crosswalk_width_sigma_m: 1.0
  crosswalk_width_min_m: 2.0
  crosswalk_width_max_m: 4.0
  crosswalk_max_iou: 0.05
  # split_lane (the paper: the rightmost lane becomes a VEHICLE left half and a BIKE right half
  # with a SOLID_WHITE line between them) or reference_overlay (the reference code: a right-half
  # BIKE lane drawn over the untouched lane, both its boundaries SOLID_WHITE).
  bike_lane_style: split_lane
  # The paper allows implicit (NONE) markings as dash/solid candidates (painted as SOLID_WHITE or
  # DASHED_WHITE); the reference does not (false). Either way each edit has one class: with true,
  # NONE -> SOLID_WHITE / DASHED_WHITE are dash/solid edits only and leave the colour table
  # (docs/stages/perturb.md, "One class per distinct edit").
  structure_change_allows_implicit: true

labels:
  # Labels of real map changes, written by tbv-rasterize as rasterize/labels.json.
  # A TbV annotation file (tbv_val_split_annotations.json); a relative path is taken from the
  # working directory. Empty = no labels. Logs the file does not list get no labels.json.
  annotations: ""
  # Which in-range rule gives each frame's is_match / category / class: paper (l-inf distance
  # to the event geometry < 20 m) or reference (Euclidean distance, as the reference's
  # evaluation computes). Both rules are always written per frame as well.
  rule: paper

splits:
  # A log's split (docs/stages/shard.md, "Splits"): the official list when it lists the log id,
  # else its parent folder's name when that is train, val or test (the AV2 layout), else
  # `unlisted` decides. The manifest says per log which rule gave the split (split_source:
  # official, folder or default).
  # The official TbV lists ({"train": [...], "val": [...], "test": [...]}: 799 / 111 / 133 ids),
  # relative to this config file's folder (else the shipped configs/); "" = no list.
  official_list: tbv_splits.json
  # default_split: a log in neither gets shard.default_split; fail: such a log fails.
  unlisted: default_split
  # true: mark the reference's synthetic-validation logs (the last 80 of the list's 799 sorted
  # train ids; the first 719 train) with synthetic_val in the manifest. They stay in split train
  # with their synthetic negatives, which is what that protocol validates on.
  synthetic_val: false

shard:
  # Each log has its own shards OUT/shards/<log_id>-000.tar, -001.tar, ...; a new one starts
  # when this many bytes would be exceeded (a sample is never split). A TbV log (~52 frames)
  # fits in one.
  max_bytes_per_shard: 1000000000
  # The split of a log neither the official list nor its folder places (splits.unlisted).
  default_split: train
  # Real val/test logs keep only no_change samples (the reference's evaluation protocol).
  eval_splits_only_no_change: true

egoview:
  # The map in the front-centre camera with LiDAR-depth occlusion (docs/method.md §6,
  # docs/stages/egoview.md). Also reads bev.half_extent_m (the local map's lane range) and the
  # perturb section (the six changes, as tbv-perturb).
  camera: ring_front_center
  # Geometry is clipped to z_cam >= near_plane_m (camera frame, metres) before projecting.
  near_plane_m: 0.5
  # Painted lines, on the ground in metres, so they shrink with distance (the reference draws
  # 10 px for every line whatever the distance): every line, doubles included, is line_width_m
  # wide; the two lines of a double mark sit +-double_line_offset_m from the boundary (TbV
  # ego-view: +-0.19 m); dashes are dash_length_m on / dash_gap_m off (TbV ego-view: 1 m / 2 m).
  line_width_m: 0.15
  double_line_offset_m: 0.19
  dash_length_m: 1.0
  dash_gap_m: 2.0
  crosswalk_stripe_m: 0.5     # nominal stripe length (ceil(L / 0.5) points, gray first)
  boundary_samples: 100       # boundaries resampled by 2-D arc length before styling
  # Tessellation: polygon triangles are subdivided until no edge exceeds max_edge_m, and line
  # centrelines are densified to line_step_m, so projected interiors follow the ground raster.
  max_edge_m: 1.5
  line_step_m: 0.5
  drivable_area_range_m: 100.0  # drivable area drawn within this l-inf box around the ego
  # Occlusion: a map pixel at depth z and range d is drawn when z <= D + slack_m * d /
  # max(d_max, slack_min_range_m), D the LiDAR depth map and d_max the largest range of the entity
  # being drawn (TbV: 3 m and 30 m). Pixels without LiDAR support are not drawn unless
  # draw_without_depth (the reference never draws them).
  occlusion: true
  slack_m: 3.0
  slack_min_range_m: 30.0
  draw_without_depth: false
  # Gate of a synthetic change: its geometry densified to gate_spacing_m must have a sample that
  # projects into the image and (gate_occlusion) passes the depth test. TbV tests only the raw
  # vertices, without occlusion (gate_occlusion: false and a large spacing come closest).
  gate_spacing_m: 0.10
  gate_occlusion: true
  # The real-change label an ego-view sample carries (labels.json, docs/method.md §9.3): an event
  # counts when visible in the camera — with the occlusion test (true: hidden behind a
  # LiDAR-observed object = not visible) or by the reference's projection-only rule (false).
  # Both verdicts are always in labels.json.
  occlusion_aware_labels: true

export:
  # tbv-export (docs/stages/export.md): the maps of the reference's layout are JPEG at this
  # quality (95: cv2.imwrite's default, what the reference writes), 4:2:0.
  jpeg_quality: 95
