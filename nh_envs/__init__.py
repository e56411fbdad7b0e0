"""nh-envs."""
