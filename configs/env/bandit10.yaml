# The 10-armed bandit (Bryan Pardo's deck): one state, one pull per episode, reward ~ N(q*(a), 1).
# algo=bandit plays the testbed (many such bandits); other algos learn this one bandit.
name: bandit10
num_envs: 64
max_episode_steps: 2
solved_return: null
k: 10
means_seed: 0           # draws q*(a) ~ N(0, 1) for this env's bandit
reward_std: 1.0
mean_std: 1.0
