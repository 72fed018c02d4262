# @package _global_
# DQN on CartPole-v1, tuned for time-to-solve (benchmarks/solve_cartpole.py).
total_frames: 50000
algo:
  lr: 0.001
