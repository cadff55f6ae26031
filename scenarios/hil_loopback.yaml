# Hardware in the loop without hardware: the synthetic walk's closed loop runs on the in-process
# twin and UR5 model, then again on an identical twin behind the FPGA and UR emulators, reached
# through the real clients over 127.0.0.1 in lockstep. summary.json `hil` reports the largest difference
# between the two estimate streams: zero with no faults injected (the fpga_* keys inject them).
# CI runs it.
format: pettwin-scenario
version: 1
kind: hil_loopback
name: hil_loopback
seed: 1
motion: synthetic
duration_s: 20
robot: ur5
loop_latency_ms: 100
predictor: gait_phase
string_offset_mm: 1.5  # the twin's best constant offset (scenarios/offset_sweep.yaml)
motion_fade_in_s: 8
