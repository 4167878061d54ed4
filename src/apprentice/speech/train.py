"""Build the speech models: domain grammar and language model, training n-best lists, correctors.

Run as ``python -m apprentice.speech.train``::

    nice python -m apprentice.speech.train --generate   # speak + decode the training set (minutes)
    python -m apprentice.speech.train                   # train the correctors (under a minute)

Writes into ``data/speech/``: ``models/`` (grammar, language model, added pronunciations),
``train_nbest.jsonl`` (one record per training utterance) and ``corrector-{search}.json``.

``--generate`` also enrols every training voice
(:func:`~apprentice.speech.enrol.enrol_synthetic_voices`: the prompts read once, with a speed,
pitch and noise drawn apart from the training utterances') and decodes each utterance a third
time, by the grammar search with its voice's transform (``grammar+mllr``), for the corrector
of enrolled operators.
"""

from __future__ import annotations

import argparse
import logging
import multiprocessing
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from apprentice.speech.asr import ENROLLED, merge_nbest
from apprentice.speech.correction import Corrector
from apprentice.speech.dataset import (
    read_jsonl,
    record,
    training_items,
    whisper_training_items,
    write_jsonl,
)
from apprentice.speech.domain import DATA_DIR, DomainModels
from apprentice.speech.enrol import enrol_synthetic_voices
from apprentice.speech.pipeline import corrector_path
from apprentice.speech.voices import TRAIN_VOICES, voice_of

log = logging.getLogger(__name__)

#: The searches ``both`` is merged from.
MERGED_SEARCHES = ("grammar", "lm")
#: The searches each utterance is decoded with, and those a corrector is trained for.
RECORDED_SEARCHES = (*MERGED_SEARCHES, "grammar" + ENROLLED)
CORRECTED_SEARCHES = ("grammar", "lm", "both", "grammar" + ENROLLED)
#: Draw of the training voices' speed, pitch and noise when they read the enrolment prompts.
ENROLMENT_DRAW = 500


def nbest_texts(rec: dict, search: str, n: int = 10) -> list[str]:
    """The n-best texts of one data-set record for ``search`` (``both`` merges the two)."""
    if search == "both":
        from apprentice.speech.asr import Hypothesis

        lists = [
            tuple(Hypothesis(t, s) for t, s in rec["searches"][x]["nbest"]) for x in MERGED_SEARCHES
        ]
        return [h.text for h in merge_nbest(*lists, n=n)]
    return [t for t, _ in rec["searches"][search]["nbest"]][:n]


def train_correctors(
    records: list[dict], models: DomainModels, directory: Path = DATA_DIR, jobs: int = 1
) -> dict[str, Path]:
    """Fit and save one corrector per search of :data:`CORRECTED_SEARCHES`.

    The correctors are fitted in ``jobs`` processes; returns where each was written.
    """
    voices = [voice_of(r["speaker"]) for r in records]
    tasks = [
        (search, [(nbest_texts(r, search), r["reference"]) for r in records], voices,
         models, corrector_path(search, directory))
        for search in CORRECTED_SEARCHES
    ]  # fmt: skip
    if jobs == 1:
        return dict(map(_fit_corrector, tasks))
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(min(jobs, len(tasks)), mp_context=context,
                             initializer=_log_to_stderr) as pool:  # fmt: skip
        return dict(pool.map(_fit_corrector, tasks))


def _log_to_stderr() -> None:
    """How this command logs (in the main process, and in its workers, which start bare)."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")


def _fit_corrector(task) -> tuple[str, Path]:
    """Fit and save one corrector (runs in a worker process of :func:`train_correctors`)."""
    search, examples, voices, models, path = task
    t0 = time.perf_counter()
    corrector = Corrector().fit(examples, models.language_model(), groups=voices)
    corrector.save(path)
    log.info("corrector for %r: %d phrases, trained in %.1f s", search,
             len(corrector.table_), time.perf_counter() - t0)  # fmt: skip
    return search, path


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(
        prog="python -m apprentice.speech.train",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--generate", action="store_true",
                        help="speak and decode the training utterances first (slow)")  # fmt: skip
    parser.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="processes speaking and decoding in parallel (default: one per CPU)",
    )
    parser.add_argument("--out", type=Path, default=DATA_DIR, help="output directory")
    parser.add_argument(
        "--whisper",
        action="store_true",
        help="the Whisper corrector instead: with --generate, speak and decode "
        "whisper_nbest.jsonl first (about 10 min with 2 processes)",
    )
    args = parser.parse_args(argv)
    _log_to_stderr()
    models = DomainModels.at(args.out / "models")
    if args.whisper:
        return _train_whisper(args, models)
    data = args.out / "train_nbest.jsonl"
    if args.generate:
        items = training_items()
        with tempfile.TemporaryDirectory(prefix="apprentice-train-") as tmp:
            transforms = enrol_synthetic_voices(TRAIN_VOICES, Path(tmp), ENROLMENT_DRAW)
            recorded = record(items, RECORDED_SEARCHES, models, jobs=args.jobs,
                              transforms=transforms)  # fmt: skip
            n = write_jsonl(recorded, data)
        log.info("wrote %d records to %s", n, data)
    records = read_jsonl(data)
    t0 = time.perf_counter()
    train_correctors(records, models, args.out, jobs=args.jobs)
    log.info("%d correctors trained in %.0f s", len(CORRECTED_SEARCHES), time.perf_counter() - t0)
    return 0


def _train_whisper(args: argparse.Namespace, models: DomainModels) -> int:
    """Generate Whisper's training n-best lists (``--generate``) and train its corrector."""
    data = args.out / WHISPER_DATA
    if args.generate:
        items = whisper_training_items()
        n = write_jsonl(record(items, ("whisper",), models, jobs=args.jobs), data)
        log.info("wrote %d records to %s", n, data)
    records = read_jsonl(data)
    examples = [(nbest_texts(r, "whisper"), r["reference"]) for r in records]
    voices = [voice_of(r["speaker"]) for r in records]
    _fit_corrector(("whisper", examples, voices, models, corrector_path("whisper", args.out)))
    print_confidence_sweep(records, models)
    return 0


#: Thresholds :func:`print_confidence_sweep` tries: (n-best confidence, log-probability per word).
CONFIDENCE_SWEEP = tuple(
    (c, w) for c in (0.0, 0.4, 0.5, 0.6, 0.7, 0.8) for w in (-9.0, -3.0, -1.5, -1.0, -0.7, -0.5)
)


def print_confidence_sweep(records: list[dict], models: DomainModels) -> None:
    """Print refusals, confident wrong commands and intent+slot accuracy per threshold pair.

    The figures are on the *training* voices, for each pair of thresholds of
    :data:`CONFIDENCE_SWEEP`: it is how :data:`~apprentice.speech.pipeline.MIN_CONFIDENCE` and
    ``MIN_WORD_LOGPROB`` were chosen. The corrector has seen these utterances, so the figures
    are optimistic.
    """
    from apprentice.dialogue.nlu import NLU
    from apprentice.speech.pipeline import SpeechPipeline, _frame_key

    nlu = NLU()
    pipeline = SpeechPipeline(search="whisper", models=models, refuse=False)
    seen = []  # (acted-on frame or None, gold, confidence, log-prob per word, stop, rules)
    for rec in records:
        texts = [t for t, _ in rec["searches"]["whisper"]["nbest"]]
        scores = [s for _, s in rec["searches"]["whisper"]["nbest"]]
        _, final, _, confidence, _ = pipeline.decide(texts, scores)
        frame = nlu.parse(final) if final else None
        gold = _frame_key(nlu.parse(rec["reference"]))
        seen.append((None if frame is None else _frame_key(frame), gold, confidence,
                     pipeline.word_logprob(texts, scores),
                     frame is not None and frame.intent == "stop",
                     frame is not None and frame.source == "rules"))  # fmt: skip
    print("confidence  logprob/word  refused %  confident wrong %  intent+slot %  (training)")
    for c, w in CONFIDENCE_SWEEP:
        refused = [f is not None and not stop and (not rules or conf < c or wl < w)
                   for f, _, conf, wl, stop, rules in seen]  # fmt: skip
        acted = [f is not None and not r for (f, *_), r in zip(seen, refused, strict=True)]
        right = [a and f == g for (f, g, *_), a in zip(seen, acted, strict=True)]
        wrong = [a and f is not None and f != g and f[0] != "unknown"
                 for (f, g, *_), a in zip(seen, acted, strict=True)]  # fmt: skip
        n = len(seen)
        print(f"{c:10.2f}  {w:12.2f}  {100 * sum(refused) / n:9.1f}  "
              f"{100 * sum(wrong) / n:17.2f}  {100 * sum(right) / n:13.1f}",
              flush=True)  # fmt: skip


#: Whisper's training n-best lists (in ``data/speech``).
WHISPER_DATA = "whisper_nbest.jsonl"


if __name__ == "__main__":
    sys.exit(main())
