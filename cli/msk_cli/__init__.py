"""The ``msk`` command line: the entry point that chooses implementations."""
