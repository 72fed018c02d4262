# @package _global_
# DQN on Atari with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo, hyperparams/dqn.yml, its `atari`
# entry), in deeprl's units. rl-zoo steps one emulator and makes a gradient step of 32 every 4 frames;
# 8 copies x 4 frames with 8 gradient steps per batch keep that replay ratio. Its target copy every
# 1,000 env steps is every 250 gradient steps (deeprl counts target_update_interval in gradient steps).
# Its exploration: epsilon from 1 to 0.01 over the first tenth of 1e7 frames. SB3's DQN is neither
# double nor Polyak-averaged: hard copies, Huber loss, gradient norm 10. The preprocessing is
# AtariWrapper's (env=atari's defaults: no-op starts, frame skip 4 with max-pooling, 84x84 grayscale,
# 4 stacked frames, clipped rewards, a lost life ends the training episode, FIRE as a game starts);
# rl-zoo's published scores are on NoFrameskip-v4 ids, without sticky actions: env.sticky=0 gives that
# protocol, ALE v5's 0.25 is the default here. Evaluations act epsilon-greedily with 0.05 (Mnih et
# al. 2015). Learning figures at 10M frames wait for a GPU; frames/s: docs/environments.md.
total_frames: 10000000
env:
  num_envs: 8
algo:
  frames_per_batch: 32
  updates_per_batch: 8
  batch_size: 32
  buffer_size: 100000
  warmup_frames: 100000
  lr: 0.0001
  gamma: 0.99
  eps_start: 1.0
  eps_end: 0.01
  eps_anneal_frames: 1000000
  double_dqn: false
  target_update: hard
  target_update_interval: 250
  loss: smooth_l1
  max_grad_norm: 10.0
eval:
  epsilon: 0.05
  interval_frames: 250000
checkpoint:
  interval_frames: 250000
