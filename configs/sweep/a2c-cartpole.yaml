# @package hydra.sweeper
# A2C on CartPole: python -m deeprl.tune algo=a2c env=cartpole tune.objective=solve_seconds
params:
  algo.lr: tag(log, interval(3e-4, 1e-2))
  algo.frames_per_batch: choice(64, 128, 256, 512)
  algo.entropy_coef: choice(0.0, 0.01)
  algo.gamma: choice(0.98, 0.99)
