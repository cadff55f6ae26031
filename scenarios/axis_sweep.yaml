# The default scenario (`pettwin run` with no file): the twin's helmet moved +-10 mm / +-10 deg
# along each axis in turn, 1 mm / 1 deg steps, as in the published accuracy test. Homed counts go
# through the estimator with the published constant string offset; errors come from the MuJoCo
# model's guide channels, the as-built deviations drawn from the seed and encoder quantization.
format: pettwin-scenario
version: 1
kind: axis_sweep
name: axis_sweep
seed: 1
string_offset_mm: 3
