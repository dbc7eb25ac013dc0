"""Command line: ``python -m synthesis <group> <command> ...``.

Each group lives in the package that owns it and exposes ``register(subparsers)``;
the parsed namespace carries ``func`` which is called with it.
"""
import argparse
import importlib
import sys

GROUPS = [
    "synthesis.corpus.cli",
    "synthesis.features.cli",
    "synthesis.models.cli",
    "synthesis.evaluate.cli",
    "synthesis.render.cli",
]


def build_parser():
    parser = argparse.ArgumentParser(prog="python -m synthesis", description=__doc__)
    sub = parser.add_subparsers(dest="group", required=True)
    for name in GROUPS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    return args.func(args) or 0


if __name__ == "__main__":
    sys.exit(main())
