"""The symbolic core: STRIPS structures, operator extraction and composition, inverse targets, predicate fitting."""
