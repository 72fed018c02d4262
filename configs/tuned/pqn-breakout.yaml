# @package _global_
# PQN on MinAtar Breakout with MinAtar's CNN, LayerNorm before each ReLU: 128 copies, 4096 frames per
# batch (32 steps each), 2 epochs of minibatches of 512, Q(0.65) targets, step size 5e-4 annealed over
# 3M frames, epsilon 1 -> 0.05 over the first 300k (benchmarks/results/pqn-2026-12-18/: the figures and
# the command).
total_frames: 3000000
env:
  num_envs: 128
algo:
  frames_per_batch: 4096
  minibatch_size: 512
  epochs: 2
  lr: 0.0005
  eps_decay: 0.1
network:
  layer_norm: true
eval:
  interval_frames: 250000
checkpoint:
  interval_frames: 500000
