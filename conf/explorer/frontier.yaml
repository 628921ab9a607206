# Directed: a node never run from this state, else head for the nearest such (state, node) pair
# by value iteration on the outcomes seen so far. Memory is kept across levels.
name: frontier
memory: exploration   # what counts as run: exploration | run (skill learning's decisions too)
