# @package _global_
# Rainbow on CartPole-v1, every component on: C51 on 51 atoms over [0, 100] (the discounted return of
# CartPole's +1 a step is below 1 / (1 - 0.99) = 100), a dueling head, prioritized replay, noisy nets,
# 3-step Double DQN targets. DQN's tuned schedule (configs/tuned/dqn-cartpole.yaml): 8 gradient steps of
# 512 per 128 frames at lr 5e-3 decaying to 1e-4, tau 0.1. Chosen on seed 0 against constant lr 1e-3,
# 4 steps of 256 at lr 2e-3, and 1-step targets: benchmarks/results/rainbow-2026-12-18/ has the figures,
# the held-out seeds and the command. Training goes on after the first confirmed solve, over the whole budget,
# the learning rate decaying to lr_end: a run stopped there held 475 on some CPUs and not on others, a full one
# ends at 500 on seeds 0-5 (benchmarks/results/rainbow-hold-2026-12-24/notes.md).
total_frames: 100000
env:
  num_envs: 16
algo:
  frames_per_batch: 128
  updates_per_batch: 8
  batch_size: 512
  lr: 0.005
  lr_end: 0.0001
  tau: 0.1
  v_min: 0.0
  v_max: 100.0
network:
  hidden_sizes: [128, 128]
eval:
  interval_frames: 2500
