# @package _global_
# PPO on Pendulum-v1 (the torch pendulum), tuned for time-to-solve (README, "Continuous control":
# the figures and the command).
total_frames: 300000
env:
  num_envs: 16
algo:
  frames_per_batch: 2048
  minibatch_size: 256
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
