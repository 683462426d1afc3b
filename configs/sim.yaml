# tbv-simulate defaults (pass with --config configs/sim.yaml; the built-in defaults are the same
# values). Command-line options (--duration, --lidar-azimuth-step-deg, --jpeg-quality) override
# the matching keys. Units are in the key names. See docs/stages/simulate.md.
sim:
  # Seconds simulated in procedural mode (real-log mode defaults to the real pose span).
  duration_s: 6.0
  # Sensor rates: ring cameras (TbV/AV2: 20 Hz) and the merged LiDAR sweep (10 Hz).
  camera_rate_hz: 20.0
  lidar_rate_hz: 10.0
  # JPEG quality of the camera images (libjpeg-turbo, 4:2:0).
  jpeg_quality: 75
  # City code in the map/raster file names. Must be a real AV2 code (ATX DTW MIA PAO PIT WDC):
  # the AV2 API's CityName enum rejects anything else. Real-log mode keeps the real log's code.
  city: PIT
  drive:
    # The seed picks the cruise speed uniformly in [min, max].
    cruise_speed_min_mps: 8.0
    cruise_speed_max_mps: 12.0
    # Speed through the intersection turn (smooth 12 m ramps before and after).
    turn_speed_mps: 7.0
    # Deceleration used to stop at the end of the route.
    brake_mps2: 2.0
    # Ego origin (rear axle) above the ground; real logs: 0.24-0.40 m, median 0.32 m.
    ego_height_m: 0.33
    # The intersection entry is reached at about this fraction of the drive.
    turn_at_fraction: 0.45
  scene:
    # True ground (0.3 m triangles) is simulated this far around the trajectory's bounding box;
    # beyond it rays see the hazy horizon colour.
    radius_m: 120.0
    # Written ground raster: heights within this distance of the drivable area, NaN beyond
    # (AV2's ROI is the drivable area grown by 5 m).
    raster_margin_m: 5.0
  town:
    # Parked cars (4.5 x 1.8 x 1.5 m boxes) beside the roads, seen by cameras and LiDAR.
    parked_cars: 6
    # Cars parked in the north/south road's bike lanes, 0.6 m over the bike-lane line, 6.5-16.5 m
    # past the intersection: they stand on markings (the ego-view occlusion test hides them).
    kerb_cars: 2
    # Lane segments are split every this many metres along each arm.
    segment_length_m: 36.0
  lidar:
    # Azimuth step of both 32-beam units (real sensors ~0.2 deg; coarse keeps test logs small).
    azimuth_step_deg: 0.8
    # Returns are kept between these ranges from the sensor.
    max_range_m: 200.0
    min_range_m: 1.0
  camera:
    # Sensor noise, grey levels (seeded per log, camera and timestamp).
    noise_sigma: 1.5
    # Per-image, per-channel gain (exposure / white balance) in [1 - j, 1 + j].
    gain_jitter: 0.04
    # Distance haze: colour blends to the horizon colour by 1 - exp(-d / haze_distance_m).
    haze_distance_m: 900.0
    # Paint the ego-vehicle body (TbV mask polygons) into front-centre and the two rear cameras.
    draw_body: true
    # Ground colours come from a lazily filled, tiled, mip-mapped cache of the world texture
    # (texels = color_at at the texel centre with the texel size as footprint; trilinear
    # sampling by the pixel's ground footprint). false = color_at per pixel (same scene, ~2x
    # slower). The truth (truth.json world_texture) is the analytic texture either way.
    texture_cache: true
    # Finest texel (level 0); each of the levels is 2x coarser (0.01 m x 8 levels: 1 cm .. 1.28 m).
    texture_cache_texel_m: 0.01
    texture_cache_levels: 8
    # Memory budget; beyond it tiles are computed privately per task (slower, identical images).
    texture_cache_max_mb: 768
    # Camera images are rendered in time windows of this length; tiles no image of the last two
    # windows used are dropped (a dropped tile is refilled identically if seen again).
    texture_cache_window_s: 1.0
  texture:
    # Painted line widths: single lines and each line of a double mark.
    line_width_m: 0.15
    double_line_width_m: 0.12
    # Centre of each line of a double mark from the boundary polyline.
    double_line_offset_m: 0.15
    # World dash rhythm (US practice 10 ft / 30 ft; the pipeline's map raster draws 1 m / 1 m).
    # The phase restarts with paint at the first vertex of every lane segment's boundary.
    dash_on_m: 3.0
    dash_off_m: 9.0
    # Stop line thickness, centred on the intersection-lane entry (the pipeline draws 0.5 m).
    stop_line_width_m: 0.45
    # Zebra crossing: bar width and bar period along the walking axis.
    crosswalk_bar_m: 0.5
    crosswalk_period_m: 1.0
    # Kerb band + concrete sidewalk width outside the drivable area; grass beyond.
    sidewalk_width_m: 3.0
    # Asphalt value-noise amplitude, grey levels.
    noise_amplitude: 7.0
  truth:
    # Orthophoto of the world texture around the trajectory in the truth folder (0 = none).
    # The exact truth is WorldTexture::from_json(truth.json["world_texture"]).color_at(x, y).
    orthophoto_m_per_px: 0.05
    orthophoto_margin_m: 20.0
