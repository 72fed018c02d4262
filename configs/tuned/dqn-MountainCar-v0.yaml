# @package _global_
# DQN on Gymnasium's MountainCar-v0 with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo, hyperparams/dqn.yml,
# MountainCar-v0), in deeprl's units: rl-zoo steps one env and makes 8 gradient steps of 128 every 16 env
# steps (train_freq 16, gradient_steps 8): one copy x 16 frames with 8 gradient steps per batch keep that
# replay ratio of 1/2. Its target copy every 600 env steps is every 300 gradient steps (deeprl counts
# target_update_interval in gradient steps); SB3's DQN is neither double nor Polyak-averaged: hard copies,
# Huber loss, gradient norm 10. Epsilon from 1 to 0.07 over 20% of the 120k frames; gamma 0.98 and a
# learning rate of 4e-3 are rl-zoo's.
total_frames: 120000
env:
  num_envs: 1
algo:
  frames_per_batch: 16
  updates_per_batch: 8
  batch_size: 128
  buffer_size: 10000
  warmup_frames: 1000
  lr: 0.004
  gamma: 0.98
  eps_start: 1.0
  eps_end: 0.07
  eps_anneal_frames: 24000
  double_dqn: false
  target_update: hard
  target_update_interval: 300
  loss: smooth_l1
  max_grad_norm: 10.0
network:
  hidden_sizes: [256, 256]
eval:
  interval_frames: 5000
