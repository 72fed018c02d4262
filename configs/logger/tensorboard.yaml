name: tensorboard       # event files in the run directory: tensorboard --logdir runs
