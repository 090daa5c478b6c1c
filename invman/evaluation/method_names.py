"""The evaluation methods' names: what the command line offers without importing the methods (and the
simulator, torch and SB3 behind them) on every call. ``methods.METHODS`` is keyed by exactly these."""

METHOD_NAMES = ("prefix", "random", "ours", "scripted", "replan", "rewind", "rl_only")
