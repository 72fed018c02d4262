# @package _global_
# PQN on CartPole-v1: 32 copies, 1024 frames per batch (32 steps each), 4 epochs of minibatches of 128,
# Q(0.65) targets, step size 0.0025 annealed over 200k frames, epsilon 1 -> 0.05 over the first 50k,
# a [64, 64] ReLU Q-network with LayerNorm. Chosen on seed 0 (first confirmed solve: 32,768 frames;
# with lr 0.001, 106,496): benchmarks/results/pqn-2026-12-18/ has the held-out seeds and the command.
total_frames: 200000
env:
  num_envs: 32
algo:
  lr: 0.0025
network:
  hidden_sizes: [64, 64]
  layer_norm: true
eval:
  interval_frames: 8192
  stop_on_solve: true
