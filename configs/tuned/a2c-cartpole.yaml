# @package _global_
# A2C on CartPole-v1 (python benchmarks/solve_cartpole.py --algo a2c; benchmarks/results/pg-cartpole-2026-12-14.md): 16 copies, 8 steps
# each per update (128 frames), GAE(0.95), one Adam step per batch. Training stops at the first
# periodic evaluation that solves the task (20 greedy episodes, mean >= 475).
total_frames: 500000
env:
  num_envs: 16
algo:
  frames_per_batch: 128
  lr: 0.001
network:
  hidden_sizes: [64, 64]
  activation: tanh
eval:
  interval_frames: 10000
  stop_on_solve: true
