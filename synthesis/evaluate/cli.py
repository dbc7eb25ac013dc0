"""`python -m synthesis evaluate ...` subcommands."""


def register(subparsers):
    parser = subparsers.add_parser("evaluate", help="evaluate commands")
    parser.add_subparsers(dest="command", required=True)
