"""Evaluation: methods and baselines, metrics, figures, the report."""
