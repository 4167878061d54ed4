"""``apprentice listen``: recognise, correct, and print the n-best and frame as JSON.

From WAV files (``apprentice listen FILE.wav ...``) or from the microphone
(``apprentice listen --microphone``, one utterance by default).
"""

from __future__ import annotations

import argparse
import json
import queue
import sys
import threading
import time

from apprentice.speech.device import add_device_argument
from apprentice.speech.whisper import ModelError, add_model_argument, second_opinion_of

__all__ = ["add_arguments", "run"]

#: Seconds ``listen --microphone`` waits after its last utterance for a stop the spotter heard.
SPOTTER_WAIT_S = 0.5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice listen``."""
    parser.description = (
        "Recognise operator speech in WAV files, or from the microphone, with Whisper tiny.en "
        "(or pocketsphinx, --search) and print, per recording, one JSON object: the n-best "
        "list with scores, the corrected sentence, the sentence after snapping onto the domain, "
        "the NLU frame, its confidence, and whether the robot would refuse it ('Sorry, I did "
        "not catch that': refused true, text empty). Audio at other rates or with several "
        "channels is converted (--strict refuses it); silence gives 'I did not hear anything'."
    )
    parser.add_argument("files", nargs="*", metavar="FILE.wav", help="recordings to recognise")
    parser.add_argument(
        "--microphone",
        action="store_true",
        help="listen to the microphone instead of files (needs sounddevice and "
        "PortAudio: pip install 'apprentice[audio]', apt-get install "
        "libportaudio2)",
    )
    add_device_argument(parser)
    parser.add_argument(
        "--vad",
        choices=("pocketsphinx", "silero"),
        default="pocketsphinx",
        help="with --microphone: who cuts utterances, pocketsphinx's endpointer (the default) or "
        "Silero VAD (0.2 s hangover; docs/speech.md says why it is not the chat's default yet)",
    )
    parser.add_argument(
        "--no-spotter",
        action="store_true",
        help="with --microphone: do not run the stop-order keyword spotter (by default a stop "
        'order it hears is printed at once as {"spotted": "stop"}, before the '
        "recogniser's line for the same words; spotted lines are not counted by --count)",
    )
    parser.add_argument(
        "--count",
        type=int,
        default=1,
        metavar="N",
        help="with --microphone: stop after N utterances (default 1; 0 = until interrupted)",
    )
    parser.add_argument(
        "--search",
        choices=("whisper", "grammar", "lm", "both"),
        default=None,
        help="whisper (the default), or pocketsphinx's grammar, domain n-gram model, or both "
        "with their n-best lists merged (the default with --speaker: grammar; see "
        "docs/speech.md)",
    )
    add_model_argument(parser, "with --search whisper: ")
    parser.add_argument("--no-correct", action="store_true", help="skip the statistical corrector")
    parser.add_argument("--no-snap", action="store_true", help="skip snapping onto the domain")
    parser.add_argument(
        "--strict",
        action="store_true",
        help="refuse audio that is not 16 kHz mono instead of converting it",
    )
    parser.add_argument(
        "--speaker",
        metavar="FILE.mllr",
        help="the operator's speaker transform (made by 'apprentice enrol')",
    )


def _print(source: dict, result) -> None:
    print(json.dumps({**source, **result.to_dict()}, ensure_ascii=False), flush=True)


def run(args: argparse.Namespace) -> int:
    """Print one JSON line per recording; returns 2 if a file or the microphone failed."""
    if bool(args.files) == args.microphone:
        print("apprentice listen: give WAV files or --microphone (one of the two)",
              file=sys.stderr)  # fmt: skip
        return 2
    if not args.microphone and (args.device is not None or args.count != 1 or args.no_spotter):
        print("apprentice listen: --device, --count and --no-spotter go with --microphone",
              file=sys.stderr)  # fmt: skip
        return 2
    if args.count < 0:
        print(f"apprentice listen: --count must be >= 0, got {args.count}", file=sys.stderr)
        return 2
    search = args.search or ("grammar" if args.speaker else "whisper")
    if search == "whisper" and args.speaker:
        print("apprentice listen: --speaker is a pocketsphinx transform: use --search grammar",
              file=sys.stderr)  # fmt: skip
        return 2
    if search != "whisper" and args.whisper_model != "tiny.en":
        print(f"apprentice listen: --whisper-model is Whisper's, not --search {search}'s",
              file=sys.stderr)  # fmt: skip
        return 2
    from apprentice.speech.microphone import Microphone
    from apprentice.speech.pipeline import SpeechPipeline

    pipeline = SpeechPipeline(search=search, correct=not args.no_correct,
                              snap=not args.no_snap, strict=args.strict,
                              speaker=args.speaker, whisper_model=args.whisper_model,
                              second_opinion=second_opinion_of(args))  # fmt: skip
    if args.microphone:
        microphone = Microphone(args.device, vad=args.vad, spotter=not args.no_spotter)
        return _listen_to_microphone(pipeline, microphone, args.count)
    status = 0
    for path in args.files:
        try:
            result = pipeline.understand_file(path)
        except ModelError as exc:  # the same for every file
            print(f"apprentice listen: {exc}", file=sys.stderr)
            return 1
        except (FileNotFoundError, ValueError) as exc:
            print(f"apprentice listen: {path}: {exc}", file=sys.stderr)
            status = 2
            continue
        _print({"file": path}, result)
    return status


def _listen_to_microphone(pipeline, microphone, count: int) -> int:
    """Print the recogniser's line of each utterance, and a stop the spotter heard at once,
    from the recording thread (not behind a recognition under way)."""
    from apprentice.speech.device import AudioDeviceError

    heard = 0
    utterances: queue.Queue = queue.Queue()
    printing = threading.Lock()  # the spotter's lines and the recogniser's, one whole at a time

    def take(item) -> None:  # runs in the recording thread
        if isinstance(item, AudioDeviceError) or not item.spotted:
            utterances.put(item)
            return
        with printing:
            print(json.dumps({"spotted": item.spotted}), flush=True)

    recording = microphone.listen(take)
    try:
        while count == 0 or heard < count:
            item = utterances.get()
            if isinstance(item, AudioDeviceError):
                raise item
            heard += 1
            result = pipeline.understand(item.samples, item.rate)
            with printing:
                _print({"utterance": heard}, result)
        # the spotter runs in a thread of its own: a stop it heard in the last utterance may
        # come just after the end-pointer's
        time.sleep(SPOTTER_WAIT_S)
    except AudioDeviceError as exc:
        print(f"apprentice listen: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        pass
    finally:
        recording.stop()  # closes the stream
    return 0
