# Tracking at 1 kHz through the combined motions (docs/trust.md): the published procedure on the
# UR3 bench, with every sample of every move solved as the tracker on the rig solves it, through
# the trust checks. The UR3 is perfect here, so that the registration carries no robot error into
# the score: what is left is the strings'. summary.json: tracking{rig, samples, rms_mm, max_mm,
# rotation_rms_deg, failures, flagged_samples, silent_jumps}. docs/trust.md gives the command for
# the designed 8-string rig.
format: pettwin-scenario
version: 1
kind: paper_study
name: combined_tracking
seed: 1
study_tracking: true
ur3_scale_error: 0
ur3_tcp_offset_error_mm: 0
ur3_repeatability_mm: 0
calibration_range_mm: 10
calibration_step_mm: 2
calibration_range_deg: 10
calibration_step_deg: 2
offset_min_mm: -2
offset_max_mm: 6
offset_step_mm: 0.25
range_mm: 10
step_mm: 1
range_deg: 10
step_deg: 1
combined_poses: 50
