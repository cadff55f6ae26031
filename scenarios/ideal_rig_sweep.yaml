# The ideal-rig accuracy sweep (the built-in default of `pettwin run`): the nominal rig moved
# along each axis in turn, exact string lengths quantized at the encoder resolution, and the
# pose recovered by forward kinematics. What is left is the error of quantization alone.
format: pettwin-scenario
version: 1
kind: ideal_rig_sweep
name: ideal_rig_sweep
seed: 1                 # draws each channel's counter phase
rig: ../models/rig_nominal.yaml
solver: production      # production | published
range_mm: 10
step_mm: 1
range_deg: 10
step_deg: 1
counts_per_mm: 60
