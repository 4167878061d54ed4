"""``apprentice say "TEXT" --out FILE.wav``: speak a sentence with espeak-ng."""

from __future__ import annotations

import argparse
import logging
import sys

from apprentice.app.languages import VOICES

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice say``."""
    parser.description = (
        "Speak TEXT with espeak-ng into a 16-bit WAV file (--out), or on the sound device when "
        "no file is given and one exists. Needs the espeak-ng binary (apt-get install espeak-ng; "
        "$APPRENTICE_ESPEAK overrides its path)."
    )
    parser.add_argument("text", nargs="+", help="what to say (quote it, or give several words)")
    parser.add_argument("--out", metavar="FILE.wav", help="write the speech to this WAV file")
    parser.add_argument(
        "--voice",
        help="espeak-ng voice with optional variant, e.g. en-gb+f2 (default: the language's "
        "voice, en-us or es)",
    )
    parser.add_argument(
        "--lang",
        choices=tuple(VOICES),
        default="en",
        help="the language of TEXT (default en); es speaks with espeak-ng's Spanish voice",
    )
    parser.add_argument("--speed", type=int, default=165, help="words per minute (default 165)")
    parser.add_argument("--pitch", type=int, default=50, help="pitch 0-99 (default 50)")
    parser.add_argument("--amplitude", type=int, default=100, help="amplitude 0-200 (default 100)")


def run(args: argparse.Namespace) -> int:
    """Speak; returns 0, or 2 with a message on stderr."""
    from apprentice.speech.device import AudioDeviceError, require
    from apprentice.speech.tts import Synthesiser, SynthesisError, Voice

    text = " ".join(args.text)
    try:
        synth = Synthesiser(
            Voice(args.voice or VOICES[args.lang], args.speed, args.pitch, args.amplitude)
        )
        if args.out:
            path = synth.to_wav(text, args.out)
            log.info("wrote %s", path)
        else:
            require("output")
            synth.play(text)
    except AudioDeviceError as exc:
        print(f"apprentice say: {exc}; write the speech to a file instead with --out FILE.wav",
              file=sys.stderr)  # fmt: skip
        return 2
    except (SynthesisError, ValueError) as exc:
        print(f"apprentice say: {exc}", file=sys.stderr)
        return 2
    return 0
