# @package _global_
# REINFORCE on CartPole-v1 (python benchmarks/solve_cartpole.py --algo reinforce; benchmarks/results/pg-cartpole-2026-12-14.md): 4 copies,
# 1024 steps each per update (4096 frames) so that most steps belong to an episode that ends inside
# the batch (only those count), a learned baseline, normalised advantages and a high step size
# (one gradient step per batch makes every step count). Training stops at the first periodic
# evaluation that solves the task (20 greedy episodes, mean >= 475).
total_frames: 1000000
env:
  num_envs: 4
algo:
  frames_per_batch: 4096
  lr: 0.01
network:
  hidden_sizes: [64, 64]
  activation: tanh
eval:
  interval_frames: 16384
  stop_on_solve: true
