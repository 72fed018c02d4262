# @package _global_
# SAC on Pendulum-v1 (the torch pendulum), tuned for time-to-solve (benchmarks/results/pendulum-2026-12-14.md:
# the figures and the command). Small networks and half a gradient step per frame: a SACLoss step with
# 64 hidden units costs under half of one with 256, and Pendulum needs no more capacity, so fewer
# and cheaper steps at a higher step size buy more learning per second.
# Evaluations are 2048 frames apart because Pendulum is solved within ~10k frames; the run records its
# first confirmed solve (time and frames) and trains on to its budget, as TD3's does: a policy stopped at
# its first confirmed solve can still score below the bar on fresh episodes
# (benchmarks/results/finals-2026-12-17/: the figures and the commands).
total_frames: 50000
env:
  num_envs: 8
algo:
  frames_per_batch: 64
  updates_per_batch: 32
  lr: 0.001
network:
  hidden_sizes: [64, 64]
eval:
  interval_frames: 2048
  stop_on_solve: false
