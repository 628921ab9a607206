"""MiniGrid environments with a fixed layout, directional actions, a tabular state and the exact
reachable state graph: ``config`` (the torch- and MiniGrid-free EnvConfig), ``minigrid_env``
(LashEnv, make_env) and ``graph`` (StateGraph, enumerate_states)."""
