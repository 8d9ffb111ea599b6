"""The flight law: one sensor frame in, one surface command out (estimator + controller)."""
