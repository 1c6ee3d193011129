"""The ``pdsim`` command line: one thin module per command, heavy libraries imported inside it."""
