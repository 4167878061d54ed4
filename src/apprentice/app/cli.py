"""The ``apprentice`` command and its sub-commands.

Each sub-command ``NAME`` is the module ``apprentice.app.commands.NAME`` (``-`` spelled ``_``),
which provides ``add_arguments(parser)`` and ``run(args) -> int``. Modules are imported only
when their sub-command runs, so ``apprentice --help`` stays fast and one part's heavy dependencies
(MuJoCo, pocketsphinx, ...) are loaded only when needed.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

from apprentice.app.logs import configure_logging, log_path

#: sub-command name -> one-line help; its module is ``apprentice.app.commands.<name>``
SUBCOMMANDS: dict[str, str] = {
    "fit": "fit a DMP+ model to a demonstration CSV, plot it",
    "reproduce": "reproduce the paper's experiments on the UJI Pen Characters",
    "demo": "run the gluing demonstration end to end (the main job)",
    "chat": "talk to the robot apprentice: typed, scripted, spoken",
    "nlu": "print the NLU frame of an utterance as JSON",
    "kb": "query, validate and serve the knowledge base",
    "listen": "recognise a WAV file: n-best, correction and frame",
    "say": "speak a sentence to a WAV file",
    "speech-bench": "benchmark recognition and correction",
    "enrol": "make an operator's speaker transform from readings",
}


VERBOSE_HELP = "also write the log, with debug messages, to stderr"


def _load(name: str) -> ModuleType:
    return importlib.import_module(f"apprentice.app.commands.{name.replace('-', '_')}")


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="apprentice",
        description="Teach a robot arm by talking to it and guiding it by hand.",
    )
    parser.epilog = (
        f"The log goes to {log_path()} ($APPRENTICE_LOG, or under $APPRENTICE_HOME), and with "
        "--verbose also to stderr, at DEBUG."
    )
    parser.add_argument("-v", "--verbose", action="store_true", help=VERBOSE_HELP)
    # --verbose is taken after the sub-command too ("apprentice chat -v")
    verbose = argparse.ArgumentParser(add_help=False)
    verbose.add_argument(
        "-v", "--verbose", action="store_true", default=argparse.SUPPRESS, help=VERBOSE_HELP
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    wanted = next((a for a in argv if a in SUBCOMMANDS), None)
    for name, help_text in SUBCOMMANDS.items():
        sp = sub.add_parser(name, help=help_text, description=help_text, parents=[verbose])
        # Only the chosen sub-command's module is imported (for its own arguments).
        if name == wanted:
            _load(name).add_arguments(sp)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(argv).parse_args(argv)
    configure_logging(verbose=args.verbose)
    return int(_load(args.command).run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
