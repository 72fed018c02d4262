# @package _global_
# DQN on Gymnasium's LunarLander-v3 (the table ran v2) with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo, hyperparams/dqn.yml,
# LunarLander-v3), in deeprl's units: rl-zoo steps one env and makes as many gradient steps of 128 as it took
# env steps (train_freq 4, gradient_steps -1): 8 copies x 4 frames with 32 gradient steps per batch keep
# that replay ratio of 1. Its target copy every 250 env steps is every 250 gradient steps (deeprl counts
# target_update_interval in gradient steps); SB3's DQN is neither double nor Polyak-averaged: hard copies,
# Huber loss, gradient norm 10. Epsilon from 1 to 0.1 over 12% of the 100k frames.
total_frames: 100000
env:
  num_envs: 8
algo:
  frames_per_batch: 32
  updates_per_batch: 32
  batch_size: 128
  buffer_size: 50000
  warmup_frames: 1000
  lr: 0.00063
  gamma: 0.99
  eps_start: 1.0
  eps_end: 0.1
  eps_anneal_frames: 12000
  double_dqn: false
  target_update: hard
  target_update_interval: 250
  loss: smooth_l1
  max_grad_norm: 10.0
network:
  hidden_sizes: [256, 256]
eval:
  interval_frames: 5000
