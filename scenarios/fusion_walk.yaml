# Fusion on the treadmill: the 15 s OpenSim treadmill recording (not shipped, read from
# ../shared/data/head-motion/ beside the checkout: see docs/walking.md), the ring carried by a
# UR5 after the fused estimate through a 100 ms loop, with an optical tracker in the room and an
# IMU on the helmet beside the strings (docs/fusion.md, "In a walk"). summary.json's `fusion`
# scores the fused estimate against the strings alone and the optical tracker alone, over the
# same run. The cases of docs/fusion.md, one --set each:
#   a string broken halfway:          --set faults=broken:3:7.5
#   the tracker occluded for 2 s:     --set tracker_occlusion_start_s=8 --set tracker_occlusion_s=2
#   the helmet slipping 2 mm:         --set slip_mm=2 --set slip_start_s=8 --set slip_duration_s=1
format: pettwin-scenario
version: 1
kind: walk
name: fusion_walk
seed: 1
motion: ../../shared/data/head-motion/opensim_subject01_walk1_treadmill_15s.trc
robot: ur5
loop_latency_ms: 100
predictor: gait_phase
string_offset_mm: 1.5  # the twin's best constant offset (scenarios/offset_sweep.yaml)
fusion: true
