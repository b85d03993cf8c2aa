"""Offline planner: a shape and a tracking-sensor spec become a plan (FLS cloud, swarms, trees, cameras, dark FLSs)."""
