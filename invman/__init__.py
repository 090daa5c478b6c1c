"""invman: learn to undo robot skills with symbolic planning and a residual policy."""

__version__ = "0.1.0"
