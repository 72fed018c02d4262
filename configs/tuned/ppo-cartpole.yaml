# @package _global_
# PPO on CartPole-v1, tuned for time-to-solve (benchmarks/results/bench-2026-12-14-summary.md: the figures and
# the command): 32 copies of the torch CartPole, 1024 frames per batch (32 steps each), 10 epochs of 2
# minibatches of 512, GAE(0.9), a high step size annealed over 200k frames. About twenty gradient
# steps per batch make it reliable across seeds (fewer epochs at a lower step size solve early on a
# lucky seed and late on the others). Training stops at the first periodic evaluation that solves the
# task (20 greedy episodes, mean >= 475), 8192 frames apart because one evaluation costs about as
# much as collecting 8k frames.
total_frames: 200000
env:
  num_envs: 32
algo:
  lr: 0.005
  epochs: 10
  minibatch_size: 512
  gae_lambda: 0.9
network:
  hidden_sizes: [64, 64]
  activation: tanh
eval:
  interval_frames: 8192
  stop_on_solve: true
