# The A-E cross of the direct-evaluation and TD examples (INFOB2KI deck): exits at A (-10) and D (+10),
# -1 per move, east from C slips to A with 0.25. Episodes start at B or E. Transition rewards.
name: five_state
num_envs: 64
max_episode_steps: 100
solved_return: null
step_reward: -1.0
exit_a: -10.0
exit_d: 10.0
slip_to_a: 0.25
