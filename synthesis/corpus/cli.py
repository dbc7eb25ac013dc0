"""`python -m synthesis corpus ...` subcommands."""


def register(subparsers):
    parser = subparsers.add_parser("corpus", help="corpus commands")
    parser.add_subparsers(dest="command", required=True)
