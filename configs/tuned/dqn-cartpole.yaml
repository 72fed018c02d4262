# @package _global_
# DQN on CartPole-v1, tuned for time-to-solve (python benchmarks/solve_cartpole.py; README).
# Few, large-batch gradient steps: each DQNLoss step costs ~4 ms of fixed overhead on 2 CPU
# cores, so a big batch with a high, decaying step size buys more learning per second than many
# small steps. Training stops at the first periodic evaluation that solves the task (20 greedy
# episodes with mean >= 475); the final evaluation then replays fresh episodes.
total_frames: 80000
env:
  num_envs: 16
algo:
  frames_per_batch: 128
  updates_per_batch: 12
  batch_size: 512
  lr: 0.002
  lr_end: 0.0001
  tau: 0.05
network:
  hidden_sizes: [128, 128]
eval:
  interval_frames: 2500
  stop_on_solve: true
