# Gymnasium CartPole-v1: +1 per step, terminated when the pole falls, truncated at 500 steps.
name: cartpole
num_envs: 8             # parallel envs stepped as one batch (tuned/dqn-cartpole.yaml: 16)
max_episode_steps: 500
solved_return: 475
