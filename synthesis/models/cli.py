"""`python -m synthesis models ...` subcommands."""


def register(subparsers):
    parser = subparsers.add_parser("models", help="models commands")
    parser.add_subparsers(dest="command", required=True)
