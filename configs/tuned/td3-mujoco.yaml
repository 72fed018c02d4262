# @package _global_
# TD3 on a MuJoCo task (env=mujoco, HalfCheetah-v5 by default): the TD3 paper's settings for the
# MuJoCo tasks (Fujimoto et al. 2018, and its author's code): [256, 256] ReLU, Adam 3e-4, batch 256,
# one critic step per frame with the actor every second, exploration noise 0.1 and smoothing noise
# 0.2 clipped at 0.5 (in units of the half-range, which is 1 in MuJoCo), 25k uniform-random frames
# first. Not tuned further here (benchmarks/results/pendulum-2026-12-14.md).
total_frames: 1000000
env:
  num_envs: 1
algo:
  frames_per_batch: 64
  updates_per_batch: 64
  batch_size: 256
  lr: 0.0003
  warmup_frames: 25000
  buffer_size: 1000000
network:
  hidden_sizes: [256, 256]
  activation: relu
eval:
  interval_frames: 20000
