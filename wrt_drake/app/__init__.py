"""Applications: the command line's commands, each a small module."""
