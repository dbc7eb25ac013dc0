"""`python -m synthesis render ...` subcommands."""


def register(subparsers):
    parser = subparsers.add_parser("render", help="render commands")
    parser.add_subparsers(dest="command", required=True)
