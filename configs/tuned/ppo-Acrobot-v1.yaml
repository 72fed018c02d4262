# @package _global_
# PPO on Gymnasium's Acrobot-v1 with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo, hyperparams/ppo.yml,
# Acrobot-v1), in deeprl's units: observations and rewards normalised (rl-zoo's normalize: VecNormalize),
# 16 copies x 256 steps per batch, SB3's minibatches of 64 and constant learning rate of 3e-4, four
# epochs, GAE lambda 0.94, no entropy bonus; SB3's MlpPolicy: two tanh layers of 64, orthogonal
# initialisation, gradient norm 0.5.
total_frames: 999424  # 244 whole batches: within rl-zoo's 1M (the collector rounds a budget up to whole batches)
env:
  num_envs: 16
  normalize_observations: true
  normalize_rewards: true
algo:
  frames_per_batch: 4096
  minibatch_size: 64
  epochs: 4
  lr: 0.0003
  anneal: false
  gamma: 0.99
  gae_lambda: 0.94
  clip_epsilon: 0.2
  entropy_coef: 0.0
  value_coef: 0.5
  max_grad_norm: 0.5
  init: orthogonal
network:
  hidden_sizes: [64, 64]
  activation: tanh
eval:
  interval_frames: 16384
