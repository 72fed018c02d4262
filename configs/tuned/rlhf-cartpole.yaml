# @package _global_
# RLHF's PPO on CartPole-v1: PPO's own tuned keys (tuned/ppo-cartpole.yaml: 32 copies, 10 epochs of 2
# minibatches of 512, GAE(0.9), step size 0.005) over a fixed budget of 100k frames, with no stop on
# solve: the RLHF benchmark (benchmarks/rlhf.py) compares the true return each setting reaches by then.
# The network is behaviour cloning's on CartPole (tuned/behaviour_cloning-cartpole.yaml): the actor
# starts as the cloned policy, so the two must match.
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
  stop_on_solve: false
