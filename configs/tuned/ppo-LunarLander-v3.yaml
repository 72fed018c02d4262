# @package _global_
# PPO on Gymnasium's LunarLander-v3 (the table ran v2) with rl-zoo's hyperparameters
# (DLR-RM/rl-baselines3-zoo, hyperparams/ppo.yml, LunarLander-v3), in deeprl's units: 16 copies x 1024
# steps per batch, SB3's minibatches of 64 and constant learning rate of 3e-4, four epochs, gamma 0.999
# and GAE lambda 0.98 (a lander's episode runs to 1000 steps), entropy bonus 0.01; no normalisation
# (rl-zoo's entry has none); SB3's MlpPolicy: two tanh layers of 64, orthogonal initialisation,
# gradient norm 0.5.
total_frames: 999424  # 61 whole batches: within rl-zoo's 1M (the collector rounds a budget up to whole batches)
env:
  num_envs: 16
algo:
  frames_per_batch: 16384
  minibatch_size: 64
  epochs: 4
  lr: 0.0003
  anneal: false
  gamma: 0.999
  gae_lambda: 0.98
  clip_epsilon: 0.2
  entropy_coef: 0.01
  value_coef: 0.5
  max_grad_norm: 0.5
  init: orthogonal
network:
  hidden_sizes: [64, 64]
  activation: tanh
eval:
  interval_frames: 32768
