"""`python -m synthesis features ...` subcommands."""


def register(subparsers):
    parser = subparsers.add_parser("features", help="features commands")
    parser.add_subparsers(dest="command", required=True)
