# @package _global_
# DQN on CartPole-v1, tuned for time-to-solve (python benchmarks/solve_cartpole.py; README).
# Few, large-batch gradient steps: each DQNLoss step costs ~3.5 ms on 2 CPU cores, so a big batch
# with a high, decaying step size buys more learning per second than many small steps. Exploration
# decays over the first 5k frames and the target network follows fast (tau 0.1): over seeds 0-9
# that halved the median frames to solve (21k, was 40k with 10k frames of exploration and tau 0.05).
# Training stops at the first periodic evaluation that solves the task (20 greedy episodes with
# mean >= 475); the final evaluation then replays fresh episodes.
total_frames: 80000
env:
  num_envs: 16
algo:
  frames_per_batch: 128
  updates_per_batch: 12
  batch_size: 512
  lr: 0.002
  lr_end: 0.0001
  tau: 0.1
  eps_anneal_frames: 5000
network:
  hidden_sizes: [128, 128]
eval:
  interval_frames: 2500
  stop_on_solve: true
