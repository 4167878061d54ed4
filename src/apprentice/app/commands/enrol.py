"""``apprentice enrol DIR -o FILE.mllr``: a speaker transform from the operator's readings.

Three steps: ``--write-prompts`` writes ``DIR/prompts.txt`` (numbered sentences); the operator
records each as ``DIR/NN.wav`` (``--speak VOICE`` has espeak-ng read the missing ones instead,
to try it without a microphone); then ``apprentice enrol DIR -o FILE.mllr`` estimates the
transform, which ``apprentice listen --speaker`` and ``apprentice chat --speech --speaker`` use.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice enrol``."""
    summary, steps = __doc__.split("\n\n")[:2]
    parser.description = f"{summary} {' '.join(steps.split())}".replace("``", "'")
    parser.add_argument("directory", metavar="DIR", help="holds prompts.txt and NN.wav")
    parser.add_argument("-o", "--out", metavar="FILE.mllr",
                        help="where to write the speaker transform (needed unless "
                             "--write-prompts)")  # fmt: skip
    parser.add_argument(
        "--write-prompts",
        action="store_true",
        help="write DIR/prompts.txt with the enrolment sentences and stop",
    )
    parser.add_argument(
        "-n",
        "--prompts",
        type=int,
        default=None,
        metavar="N",
        help="with --write-prompts: how many sentences (default 30)",
    )
    parser.add_argument(
        "--speak",
        metavar="VOICE",
        help="synthesise the missing recordings with this espeak-ng voice",
    )


def _read_prompts(path: Path) -> list[tuple[str, str]]:
    """(number, sentence) pairs of a prompts file; ``ValueError`` names a bad line."""
    pairs = []
    for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        number, tab, sentence = line.partition("\t")
        if not tab or not number.isdigit() or not sentence.strip():
            raise ValueError(f"{path}, line {k}: expected 'NN<TAB>sentence', got {line!r}")
        pairs.append((number, sentence.strip()))
    return pairs


def run(args: argparse.Namespace) -> int:
    """Write the prompts, or synthesise and estimate; returns 2 on bad input."""
    from apprentice.fileio import write_text_atomic
    from apprentice.speech import audio
    from apprentice.speech.enrol import N_PROMPTS, EnrolmentError, enrol, prompts

    directory = Path(args.directory)
    prompts_file = directory / "prompts.txt"
    if args.write_prompts:
        directory.mkdir(parents=True, exist_ok=True)
        sentences = prompts(args.prompts or N_PROMPTS)
        write_text_atomic(
            prompts_file, "".join(f"{k:02d}\t{s}\n" for k, s in enumerate(sentences, 1))
        )
        print(
            f"{prompts_file}: {len(sentences)} sentences; record each as "
            f"{directory}/NN.wav, then run: apprentice enrol {directory} -o FILE.mllr"
        )
        return 0
    if not args.out:
        print("apprentice enrol: -o FILE.mllr is needed (or --write-prompts)", file=sys.stderr)
        return 2
    try:
        pairs = _read_prompts(prompts_file)
    except (OSError, ValueError) as exc:
        print(f"apprentice enrol: {exc} (write it with --write-prompts)", file=sys.stderr)
        return 2
    if args.speak:
        from apprentice.speech.tts import Synthesiser, Voice, write_wav

        synth = Synthesiser(Voice(args.speak))
        for number, sentence in pairs:
            wav = directory / f"{number}.wav"
            if not wav.exists():
                write_wav(wav, *synth.synthesise(sentence))
    recordings = []
    for number, sentence in pairs:
        wav = directory / f"{number}.wav"
        if not wav.exists():
            log.warning("no recording %s for %r: left out", wav, sentence)
            continue
        samples, rate = audio.read_wav(wav)
        recordings.append((samples, rate, sentence))
    try:
        done = enrol(recordings, args.out)
    except (EnrolmentError, FileNotFoundError, ValueError) as exc:
        print(f"apprentice enrol: {exc}", file=sys.stderr)
        return 2
    left_out = f", left out {list(done.rejected)}" if done.rejected else ""
    print(
        f"{done.path}: speaker transform from {done.n_recordings - len(done.rejected)} "
        f"recordings ({done.audio_s:.0f} s){left_out}"
    )
    return 0
