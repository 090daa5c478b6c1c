"""Residual operator learning: predicate-derived reward, handoff snapshots, residual env, SAC training."""
