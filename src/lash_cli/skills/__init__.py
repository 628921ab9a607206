"""The skill DAG and everything that builds and runs it: ``dag`` and ``storage`` (the library
and its folder on disk), ``execute`` (the Walker that runs nodes), ``model`` (the outcome model
and value iteration), ``explore`` (explorers), ``purpose`` (the eigen-purpose reward),
``learner`` and ``planner`` (the two skill learners) and ``stats`` (skills against exact
ground truth)."""
