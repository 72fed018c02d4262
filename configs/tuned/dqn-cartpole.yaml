# @package _global_
# DQN on CartPole-v1, tuned for time-to-solve (benchmarks/results/bench-2026-12-14-summary.md: the figures and
# the command). Few, large-batch gradient steps at a high step size: on networks this small a step's
# fixed cost (Python, the optimizer) dominates, so 8 steps of 512 per 128 frames at lr 5e-3 (decaying
# to 1e-4, so that a solved policy is not unlearned as the buffer fills with successful episodes) buy
# more learning per second than many small steps. The short exploration (5k frames) and the fast
# target network (tau 0.1) were chosen by the same time-to-solve sweep.
# Training stops at the first periodic evaluation that solves the task (20 greedy episodes with
# mean >= 475); the final evaluation then replays fresh episodes.
total_frames: 80000
env:
  num_envs: 16
algo:
  frames_per_batch: 128
  updates_per_batch: 8
  batch_size: 512
  lr: 0.005
  lr_end: 0.0001
  tau: 0.1
  eps_anneal_frames: 5000
network:
  hidden_sizes: [128, 128]
eval:
  interval_frames: 2500
  stop_on_solve: true
