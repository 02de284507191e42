"""The `pathlife` command line: the top layer, the only one that knows argv, exit codes and the terminal."""
