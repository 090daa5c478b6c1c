"""The task model: a task folder's task.toml, its settings and overrides, where task folders are found, demonstration files."""
