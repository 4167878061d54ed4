"""The ``apprentice`` command and its sub-commands.

Each sub-command ``NAME`` is the module ``apprentice.app.commands.NAME`` (``-`` spelled ``_``),
which provides ``add_arguments(parser)`` and ``run(args) -> int``. Modules are imported only
when their sub-command runs, so ``apprentice --help`` stays fast and one part's heavy dependencies
(MuJoCo, pocketsphinx, ...) are loaded only when needed.

Errors: :func:`main` is the one handler of the command. Whatever a sub-command raises becomes one
line on standard error, ``apprentice: error: MESSAGE`` (the message names the file and line where
there is one), and exit status 2 -- the status argparse gives a bad option, whose message is one
line too. ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType
from typing import NoReturn

from apprentice.app.logs import configure_logging, log_path
from apprentice.errors import one_line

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
    "serve": "run some units in this process, talking to the others over Zenoh",
    "ros-bridge": "the system's topics and stop service on a ROS 1 master",
    "station": "start the whole system on the simulated robot and serve the operator station",
}


VERBOSE_HELP = "also write the log, with debug messages, to stderr"


def _load(name: str) -> ModuleType:
    return importlib.import_module(f"apprentice.app.commands.{name.replace('-', '_')}")


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, like every other error."""

    def error(self, message: str) -> NoReturn:
        where = self.prog.removeprefix("apprentice").strip()
        self.exit(
            2,
            f"apprentice: error: {where + ': ' if where else ''}{message} "
            f"(see {self.prog} --help)\n",
        )


_DEBUG_HELP = "on an error, show the Python traceback instead of the one-line message"


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    parser = _Parser(
        prog="apprentice",
        description="Teach a robot arm by talking to it and guiding it by hand.",
    )
    parser.epilog = (
        f"The log goes to {log_path()} ($APPRENTICE_LOG, or under $APPRENTICE_HOME), and with "
        "--verbose also to stderr, at DEBUG."
    )
    parser.add_argument("-v", "--verbose", action="store_true", help=VERBOSE_HELP)
    parser.add_argument("--debug", action="store_true", help=_DEBUG_HELP)
    # also accepted after the sub-command; SUPPRESS keeps the sub-parser from resetting them
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "-v", "--verbose", action="store_true", default=argparse.SUPPRESS, help=VERBOSE_HELP
    )
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=_DEBUG_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    wanted = next((a for a in argv if a in SUBCOMMANDS), None)
    for name, help_text in SUBCOMMANDS.items():
        sp = sub.add_parser(name, help=help_text, description=help_text, parents=[common])  # type: ignore[list-item]  # typeshed
        # Only the chosen sub-command's module is imported (for its own arguments).
        if name == wanted:
            _load(name).add_arguments(sp)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``apprentice`` command; returns its exit status.

    0 on success, what the sub-command returns otherwise (1: "found a problem", e.g. validation
    violations), 2 on a usage error or any error raised by the sub-command (one line on standard
    error, or the traceback with ``--debug``), 130 on Ctrl-C.
    """
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(argv).parse_args(argv)
    try:
        command = _load(args.command)
        configure_logging(verbose=args.verbose, service=getattr(command, "SERVICE", False))
        return int(command.run(args) or 0)
    except KeyboardInterrupt:
        print("apprentice: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if args.debug:
            raise
        print(f"apprentice: error: {one_line(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
