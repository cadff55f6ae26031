# The design spec of models/rig_8string.yaml (docs/geometry-design.md). Reproduce the rig with
#   pettwin design models/rig_8string.design.yaml --out models/rig_8string.yaml --report results/rig_8string
# Millimetres and degrees; every key but format, version, base and helmet has a default.
format: pettwin-design-spec
version: 1
name: rig_8string
strings: 8
seed: 1
baseline: rig_nominal.yaml   # analysed the same way, for the comparison (relative to this file)
# Where the points may go: cylindrical shells about the ring axis, any azimuth. B_i in the ring
# frame (the published ones sit at radius 130.7, z 73.7), H_i in the helmet frame (radius 117.7,
# z 42.1: on the 250 mm design sphere).
base: {radius_mm: [130, 175], z_mm: [40, 110]}
helmet: {radius_mm: [100, 125], z_mm: [20, 70]}
# Every axis at once; a second solution counts anywhere in the box grown by the margins.
workspace: {translation_mm: 10, rotation_deg: 10, margin_translation_mm: 5, margin_rotation_deg: 5}
constraints:
  ring_bore_mm: 300
  helmet_sphere_mm: 250
  helmet_clearance_mm: 15      # base points from the helmet sphere at the nominal pose
  string_separation_mm: 3      # between any two strings, at every pose
  string_body_angle_deg: 80    # string to the helmet's outward direction at its eyelet
  length_mm: [10, 200]         # the encoders' 200 mm range
  base_spacing_mm: 35          # encoder bodies
  helmet_spacing_mm: 10        # eyelet posts
  channel_tilt_deg: 70         # string to the channel axis (the ring's -z)
errors:
  base_sd_mm: 0.15             # laser-cut acrylic
  helmet_sd_mm: 0.25           # 3D-printed ABS
  counts_per_mm: 60
  tcp_sd_mm: 0.5               # the hand-set TCP
objective: {condition_target: 15, error_per_length_target: 2.5}
effort:
  restarts: 8
  iterations: 6000
  search_poses: 96
  verify_poses: 3000
  uniqueness_poses: 200
  uniqueness_starts: 96
  mc_trials: 100
  mc_poses: 50
