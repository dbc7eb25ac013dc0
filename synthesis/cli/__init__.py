"""Command line: ``python -m synthesis <group> <command> ...``.

One module per group (corpus, features, models, evaluate, render), each exposing
``register(subparsers)``; the parsed namespace carries ``func``, which is called with it.
This package is the top of ``synthesis``: it may import every layer, and nothing imports it.
"""
import argparse
import importlib
import sys

GROUPS = [
    "synthesis.cli.corpus",
    "synthesis.cli.features",
    "synthesis.cli.models",
    "synthesis.cli.evaluate",
    "synthesis.cli.render",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m synthesis",
                                     description="Command line: ``python -m synthesis <group> <command> ...``.")
    sub = parser.add_subparsers(dest="group", required=True)
    for name in GROUPS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from synthesis.corpus.base import CorpusError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args) or 0
    except CorpusError as error:
        # A corpus the command cannot open (a malformed label file, no such folder) or use as asked (a
        # speaker it lacks): the message names the file and line, or what the corpus has; a traceback would
        # bury it. (`corpus check` reports such files itself.)
        print(f"error: {error}", file=sys.stderr)
        return 2
