# Reference parity: configs/default.yaml with every place where tbvgen deliberately differs from
# the TbV reference code (johnwlambert/tbv @ff77e1c, docs/method.md) switched to the reference's
# behaviour. docs/parity.md lists each difference, its default and why the default is what it is.
# Not switchable (the reference's geometry defects, docs/parity.md "Not reproduced"): the
# principal point taken as the image centre, rays through pixel corners, first-hit instead of
# nearest-hit, the ego-aligned mesh, the 2001st row and column left black.
base: default.yaml

groundmesh:
  edge: drop                     # cells with an unknown (NaN) corner height are left out

ortho:
  max_range_m: none              # no casting range cut: the ground mesh bounds the rays
  fill: linear_triangulation     # linear over the Delaunay triangulation, inside the hull
  jpeg_quality: 95               # cv2.imwrite's default quality

rasterize:
  reference_window_offset: true  # map window trunc(e) - 20 m: offset by frac(e) from the sensor
  entity_order: file             # entities drawn (and perturbation candidates listed) in file order

perturb:
  bike_lane_style: reference_overlay        # a right-half BIKE lane over the untouched lane
  structure_change_allows_implicit: false   # dash/solid candidates: painted markings only

labels:
  rule: reference                # Euclidean distance < 20 m to the event geometry

egoview:
  gate_occlusion: false          # a synthetic change needs a projecting sample, no depth test
  occlusion_aware_labels: false  # real-change visibility: projection only
