# @package _global_
# Behaviour cloning on CartPole-v1 with PPO's tuned network (tuned/ppo-cartpole.yaml): a clone is the
# supervised policy RLHF starts from (tuned/rlhf-cartpole.yaml), whose actor has this shape.
network:
  hidden_sizes: [64, 64]
  activation: tanh
