"""One module per ``hcdamp`` subcommand, each with ``register(subparsers)``."""
