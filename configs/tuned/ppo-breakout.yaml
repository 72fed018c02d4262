# @package _global_
# PPO on MinAtar Breakout with the policy-gradient family's pixel-game default, the MLP ([256, 256],
# relu; the algorithm's pixel_network is None): 64 copies x 64 steps per batch (4096 frames), 8 epochs
# of 4 minibatches of 1024, lr 1e-3 annealed, 3M frames (benchmarks/results/minatar-2026-12-14.md, with the
# figures). The 8 epochs keep every seed learning: with 4, a seed's policy can lose its entropy early
# and stay at a low score; the MLP learns faster here than MinAtar's CNN.
total_frames: 3000000
env:
  num_envs: 64
algo:
  frames_per_batch: 4096
  minibatch_size: 1024
  epochs: 8
  lr: 0.001
eval:
  interval_frames: 250000
checkpoint:
  interval_frames: 250000
