# deeprl: one run = algo x env x network, plus what every run shares.
# The algo group's options are the algorithms' Config dataclasses (deeprl/algos/<name>.py), the deep envs'
# their dataclasses in deeprl/config/envs.py, the loggers' theirs in deeprl/config/loggers.py; the course
# MDPs and networks are YAML files here.
# tuned/<algo>-<env>.yaml holds hyperparameters tuned for that pair; it is applied automatically,
# and anything can still be overridden from the command line (key=value).
defaults:
  - deeprl_run_keys     # seed, device, total_frames, eval.*, checkpoint.*, ...: deeprl/config/run_keys.py
  - _self_
  - algo: dqn
  - env: cartpole
  - network: mlp
  - logger: tensorboard
  - optional tuned: ${algo}-${env}
  - override hydra/job_logging: none  # deeprl writes the run's train.log itself (deeprl/run/directory.py)

hydra:
  # hydra.run.dir: deeprl.train sets it (deeprl.train.default_run_dir: runs/<algo>-<env>/<date>_<time>-s<seed>,
  # the Python API's layout too) unless the command line does, so it knows which directories a refused run made
  job:
    chdir: false
  output_subdir: null   # no .hydra/: deeprl writes the resolved config.yaml and train.log itself, and a refused
                        # command (a bad network, a directory in use) must leave nothing in the run directory
