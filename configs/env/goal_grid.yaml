# The 3x2 grid of Bryan Pardo's Q-learning example (after Mitchell, ch. 13): deterministic moves,
# +100 on entering the goal G (top right, terminal), 0 otherwise; the reward spreads back from G.
# Transition rewards R(s, a, s'); states named A-E and G (deeprl/envs/course.py: goal_grid).
name: goal_grid
num_envs: 64
max_episode_steps: 100
solved_return: null
goal_reward: 100.0
