# @package _global_
# Recurrent PPO on CartPole starts from PPO's tuned settings there (tuned/ppo-cartpole.yaml: the [64, 64] tanh
# network after the recurrent layer, an evaluation every 8192 frames, stop on the first confirmed solve);
# +pomdp=recurrent_ppo-cartpole hides the velocities and sets what the recurrent policy needs on top.
defaults:
  - ppo-cartpole
  - _self_
