# @package _global_
# GAIL's PPO on CartPole-v1: PPO's own tuned keys (tuned/ppo-cartpole.yaml: 32 copies, 10 epochs of 2
# minibatches of 512, GAE(0.9), step size 0.005) over 100k frames, stopping at the first confirmed solve
# by the true return.
total_frames: 100000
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
