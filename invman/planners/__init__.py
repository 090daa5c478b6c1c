"""Planners chosen by name: bfs, pyperplan[:SEARCH], up:ENGINE, cmd:TEMPLATE (see ``registry``)."""
