"""``apprentice chat``: talk to the robot apprentice, typed, from a script, or spoken.

The chat itself is :mod:`apprentice.app.chat`; this module reads the arguments and chooses its
input source and output sink: typed lines and printed replies by default, a script file with
``--script``, and spoken input and output with ``--speech`` (from recordings or the microphone),
which :func:`apprentice.speech.chat_io.speech_io` provides.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import importlib
import sys
from typing import TYPE_CHECKING

from apprentice.app.languages import (
    LANGUAGE_NAMES,
    RECOGNISED,
    add_language_arguments,
    no_recogniser,
    operator_nlg,
    operator_nlu,
    robot_synthesiser,
)
from apprentice.speech.device import add_device_argument
from apprentice.speech.whisper import add_model_argument

if TYPE_CHECKING:
    from apprentice.app.chat import Attach, InputSource, OutputSink
    from apprentice.app.session import SessionConfig

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice chat``."""
    parser.description = (
        "Talk to the robot apprentice. Type what you would say ('glue the head of the bear at "
        "20 mm/s in point mode', 'start teaching', 'stop'); 'help' lists what it understands. "
        "With --robot sim the MuJoCo iiwa does the work (the LAP controller, kinaesthetic "
        "teaching by a virtual operator, the watchdog); without it (--robot playback, the "
        "default) demonstrations are recorded paths and executions are played back on a "
        "clock, with the real DMP+ learning and the real knowledge base."
    )
    parser.add_argument(
        "--robot",
        choices=("playback", "sim"),
        default="playback",
        help="'sim': drive the simulated KUKA iiwa (MuJoCo, in real time when typed, as fast "
        "as it goes with --script); 'playback' (default): no robot, paths played on a clock",
    )
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--script",
        metavar="FILE",
        help="run a scripted session (one operator line per line, '#' comments) "
        "and print the transcript",
    )
    source.add_argument(
        "--speech",
        action="store_true",
        help="spoken input and output (needs apprentice.speech.chat_io); with --lang es the "
        "robot speaks Spanish and you type, as no Spanish recogniser is available offline",
    )
    parser.add_argument(
        "--speaker",
        metavar="FILE.mllr",
        help="with --speech: the operator's speaker transform (made by 'apprentice enrol'; "
        "pocketsphinx's, so it selects --recogniser pocketsphinx)",
    )
    parser.add_argument(
        "--recogniser",
        choices=("whisper", "pocketsphinx"),
        default=None,
        help="with --speech: Whisper tiny.en (the default) or pocketsphinx's command grammar "
        "(better on espeak-ng voices, worse on others and on new phrasings: docs/speech.md)",
    )
    add_model_argument(parser, "with --speech and Whisper: ")
    parser.add_argument(
        "--microphone",
        action="store_true",
        help="with --speech: listen to the microphone (the default when stdin "
        "is a terminal and an input device exists; otherwise WAV paths are "
        "read from stdin); while the robot speaks, only a stop order is "
        "taken from it (the microphone hears the loudspeaker), and a stop "
        "said over the robot's voice is not recognised unless "
        "--echo-cancel: keep the stop button at hand",
    )
    parser.add_argument(
        "--barge-in",
        action="store_true",
        help="with --microphone: take everything the operator says while the "
        "robot speaks (for a headset, or a microphone that does not hear "
        "the loudspeaker)",
    )
    parser.add_argument(
        "--echo-cancel",
        action="store_true",
        help="with --microphone (experimental): play the robot's voice and "
        "record through one duplex stream in a process of its own that "
        "cancels the robot's echo, so that a stop said over its voice is "
        "heard (11 of 18, benchmarks/bench_barge_in.py); it needs a machine "
        "that is not busy: under load the cancelling failed",
    )
    parser.add_argument(
        "--vad",
        choices=("pocketsphinx", "silero"),
        default="pocketsphinx",
        help="with --microphone: who cuts utterances, pocketsphinx's endpointer (the default) "
        "or Silero VAD (docs/speech.md: 'End-pointing')",
    )
    parser.add_argument(
        "--no-spotter",
        action="store_true",
        help="with --microphone: do not run the stop-order keyword spotter beside the "
        "recogniser (by default a spoken 'stop', 'halt', 'stop the robot' ... is taken about "
        "0.2 s after it is said, instead of after recognition: benchmarks/bench_stop_latency.py)",
    )
    add_device_argument(parser)
    add_language_arguments(parser)
    parser.add_argument(
        "--store",
        metavar="DIR",
        help="knowledge-base directory (default: the persistent default store)",
    )
    parser.add_argument(
        "--memory", action="store_true", help="use a throw-away in-memory knowledge base"
    )
    parser.add_argument(
        "--models", metavar="DIR", help="where learned models are written (default: <home>/models)"
    )
    parser.add_argument(
        "--demos",
        metavar="DIR",
        help="directory of recorded demonstration CSVs, labelled '<figurine>' or "
        "'<figurine>/<part>' (default: paths traced along the figurines)",
    )
    parser.add_argument(
        "--time-scale",
        type=float,
        default=0.02,
        metavar="S",
        help="playback clock: wall seconds per second of robot path (default 0.02; 0 = instantly)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the wording (default 0)")
    parser.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="talk to a system running in other processes (the dialogue of 'apprentice serve'),"
        " e.g. tcp/127.0.0.1:7447; typed, with --script, or spoken with --speech (recognised "
        "and spoken in this process)",
    )


def _config(args: argparse.Namespace) -> tuple[SessionConfig, Attach | None]:
    """The session's configuration, and what runs beside it (the simulated robot's units)."""
    from apprentice.app.session import SessionConfig
    from apprentice.knowledge import default_home, default_store_path
    from apprentice.skills import RecordedDemonstrations

    if args.time_scale < 0:
        raise ValueError(f"--time-scale must be >= 0, got {args.time_scale}")
    if args.robot == "sim" and args.demos:
        raise ValueError("--demos is for --robot playback: the simulated arm is taught by hand")
    store = None if args.memory else (args.store or default_store_path())
    config = SessionConfig(
        store=store,
        models_dir=args.models or (default_home() / "models"),
        demonstrations=RecordedDemonstrations.from_directory(args.demos) if args.demos else None,
        time_scale=args.time_scale,
        seed=args.seed,
        nlu=operator_nlu(args) if args.lang != "en" else None,
        nlg=operator_nlg(args, seed=args.seed),
    )
    if args.robot != "sim":
        return config, None
    from apprentice.app.session import open_knowledge
    from apprentice.app.sim import HEARTBEAT_TIMEOUT_S, sim_controller
    from apprentice.robot.kinaesthetic import KinaestheticDemonstrations
    from apprentice.watchdog import WatchdogConfig

    # the arm takes the workpieces' outlines from the knowledge base: it is opened here (and
    # closed by run()), and the session is given it
    config.knowledge = open_knowledge(config.store)
    controller = sim_controller(0.0 if args.script else 1.0, config.knowledge)
    config.controller = controller
    config.demonstrations = KinaestheticDemonstrations(controller, seed=args.seed)
    config.watchdog = WatchdogConfig(heartbeat_timeout_s=HEARTBEAT_TIMEOUT_S)
    return config, None  # the session puts the arm on its bus, with the watchdog


def _speech_io(args: argparse.Namespace) -> tuple[InputSource, OutputSink]:
    try:
        module = importlib.import_module("apprentice.speech.chat_io")
    except ImportError as exc:
        raise RuntimeError(
            f"spoken chat needs apprentice.speech.chat_io, which is not available here ({exc})"
        ) from exc
    if args.lang in RECOGNISED:
        return module.speech_io(args)
    # no recogniser of the operator's language: typed lines in, the robot's voice out
    from apprentice.app.chat import ConsoleInput

    name = LANGUAGE_NAMES[args.lang]
    print(f"({no_recogniser(args.lang)}. Type your lines; the robot answers aloud in {name}.)",
          flush=True)  # fmt: skip
    return ConsoleInput(), module.SpeechOutput(robot_synthesiser(args.lang))


def run(args: argparse.Namespace) -> int:
    """Run the chat; returns the exit status."""
    # imported here: ``apprentice chat --help`` does not load the dialogue system
    from apprentice.app.chat import (
        ConsoleInput,
        PrintSink,
        read_script,
        run_interactive,
        run_scripted,
    )

    try:
        for option, given in (("--speaker", args.speaker), ("--microphone", args.microphone),
                              ("--device", args.device),
                              ("--recogniser", args.recogniser),
                              ("--whisper-model", args.whisper_model != "tiny.en")):  # fmt: skip
            if given and not args.speech:
                raise ValueError(f"{option} is an option of spoken input: add --speech")
        for option, given in (("--device", args.device), ("--barge-in", args.barge_in),
                              ("--echo-cancel", args.echo_cancel),
                              ("--no-spotter", args.no_spotter),
                              ("--vad", args.vad != "pocketsphinx")):  # fmt: skip
            if given and not args.microphone:
                raise ValueError(f"{option} is an option of the microphone: add --microphone")
        if args.lang != "en" and args.connect:
            raise ValueError(f"--lang {args.lang} does not go with --connect: the remote units "
                             "understand and speak their own language")  # fmt: skip
        if args.speech and args.lang not in RECOGNISED:
            for option, given in (("--microphone", args.microphone), ("--speaker", args.speaker),
                                  ("--recogniser", args.recogniser)):  # fmt: skip
                if given:
                    raise ValueError(
                        f"{option} with --lang {args.lang}: {no_recogniser(args.lang)}"
                    )
        if args.connect:
            from apprentice.app.remote_chat import run_remote

            if args.robot == "sim":
                raise ValueError("--robot sim runs the arm here: it does not go with --connect")
            lines = read_script(args.script) if args.script else None
            source, sink = _speech_io(args) if args.speech else (ConsoleInput(), PrintSink())
            return run_remote(args, lines, source, sink)
        lines = read_script(args.script) if args.script else None
        config, attach = _config(args)
        with contextlib.ExitStack() as opened:
            if config.knowledge is not None:
                opened.callback(config.knowledge.close)
            if lines is not None:
                transcript = asyncio.run(run_scripted(config, lines, attach))
                for who, text in transcript:
                    print(f"{who}: {text}")
                return 0
            source, sink = _speech_io(args) if args.speech else (ConsoleInput(), PrintSink())
            asyncio.run(run_interactive(config, source, sink, attach))
            return 0
    # OSError: missing files; RuntimeError: also a missing translation engine or pair
    except (ValueError, OSError, RuntimeError, TimeoutError) as exc:
        print(f"apprentice chat: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
