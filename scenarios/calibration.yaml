# Kinematic calibration on the UR3 bench (docs/calibration.md): the twin built with the seed's
# as-built deviations, the UR3 with its error model (dial-table scale error, TCP offset error,
# repeatability) moves the helmet through the published 66-pose pattern and a designed pose set,
# the rig is calibrated from the reported poses and raw counts, and the nominal, constant-offset
# and calibrated models are scored on held-out poses (combined motions and single-axis poses).
format: pettwin-scenario
version: 1
kind: calibration
name: calibration
seed: 1
calibration_poses: 200
calibration_candidates: 600
holdout_poses: 40
calibration_loss: none
