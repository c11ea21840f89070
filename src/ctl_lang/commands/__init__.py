# commands - one module per `ctl` subcommand; each has register(subparsers) and a handler
