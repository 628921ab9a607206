# The frontier explorer over the primitives for the ε-share of decisions and, for the rest, the
# greedy policy planned on this run's outcomes and rewards (exact observations as keys): lash
# solve's solve.mode=planned solve.explore=frontier without skills, the control for it.
name: frontier_planned
