"""The spine: the pass graph and its planner, the run-wide frame, timing, one analysis, and sweeps of many."""
