# deeprl.tune study 'ppo-cartpole': trial 15, solve_frames 12288
algo:
  lr: 0.002186029832942279
  epochs: 2
  minibatch_size: 256
  clip_epsilon: 0.15746319084606689
  entropy_coef: 0.01
  gamma: 0.99
