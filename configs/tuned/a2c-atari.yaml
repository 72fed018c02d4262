# @package _global_
# A2C on Atari with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo, hyperparams/a2c.yml, its `atari`
# entry) over SB3's A2C defaults, in deeprl's units: 16 copies x 5 steps per batch, lr 7e-4 (constant),
# entropy 0.01, value coefficient 0.25, gamma 0.99, GAE lambda 1 (n-step returns), gradient norm 0.5, no
# advantage normalisation, orthogonal initialisation, the Nature CNN shared by both heads. One
# departure: rl-zoo's RMSprop (TF-style, eps 1e-5) is Adam here, the optimizer deeprl's policy-gradient
# algorithms share (eps 1e-5). The preprocessing and the evaluation: configs/tuned/dqn-atari.yaml.
total_frames: 10000000
env:
  num_envs: 16
algo:
  frames_per_batch: 80
  lr: 0.0007
  anneal: false
  entropy_coef: 0.01
  value_coef: 0.25
  gamma: 0.99
  advantage: gae
  gae_lambda: 1.0
  max_grad_norm: 0.5
  normalize_advantage: false
  init: orthogonal
  shared_torso: true
  torso_features: 512
eval:
  epsilon: 0.05
  interval_frames: 250000
checkpoint:
  interval_frames: 250000
