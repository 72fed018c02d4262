# @package _global_
# GAIL's PPO on Pendulum-v1: PPO's own tuned keys and budget (tuned/ppo-pendulum.yaml: the figures
# and the commands that chose them are named there).
total_frames: 300000
env:
  num_envs: 32
algo:
  frames_per_batch: 4096
  minibatch_size: 512
  epochs: 10
  lr: 0.001
  gamma: 0.95
  gae_lambda: 0.95
  entropy_coef: 0.0
  max_grad_norm: 10.0
network:
  hidden_sizes: [64, 64]
  activation: relu
eval:
  interval_frames: 8192
  stop_on_solve: false
