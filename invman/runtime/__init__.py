"""How invman runs as a process: atomic outputs, interrupts honoured at safe points, checked command-line values."""
