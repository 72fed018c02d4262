# @package hydra.sweeper
# SAC on Pendulum: python -m deeprl.tune algo=sac env=pendulum tune.objective=solve_seconds
params:
  algo.lr: tag(log, interval(3e-4, 3e-3))
  algo.batch_size: choice(128, 256, 512)
  algo.gamma: choice(0.95, 0.98, 0.99)
