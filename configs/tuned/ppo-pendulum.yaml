# @package _global_
# PPO on Pendulum-v1 (the torch pendulum), tuned for time-to-solve (benchmarks/results/pendulum-2026-12-14.md:
# the figures and the command). rl-zoo's discount and GAE (gamma 0.9: a swing-up pays within ~10
# steps, and a short horizon keeps the value targets low-variance; lambda 0.95), no entropy bonus,
# ten epochs per batch. 32 torch copies and 4096 frames per batch (128 steps each) with minibatches
# of 512 keep a gradient step cheap; with 16 copies and minibatches of 256 the first solve came
# later on two seeds of 0-2 (benchmarks/results/pendulum-ppo-2026-12-15.md).
# A squashed Gaussian (algo.distribution=auto) with a state-independent log std starting at 0.
# Training stops at the first periodic evaluation that solves the task (20 greedy episodes, mean
# >= -200), 8192 frames apart.
total_frames: 300000
env:
  num_envs: 32
algo:
  frames_per_batch: 4096
  minibatch_size: 512
  epochs: 10
  lr: 0.001
  gamma: 0.9
  gae_lambda: 0.95
  entropy_coef: 0.0
network:
  hidden_sizes: [64, 64]
  activation: tanh
eval:
  interval_frames: 8192
  stop_on_solve: true
