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
import itertools
import logging
import multiprocessing
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from apprentice.speech.asr import ENROLLED, merge_nbest
from apprentice.speech.correction import Corrector, content_words
from apprentice.speech.dataset import (
    WHISPER_BATCHES,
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


def new_corrector(search: str) -> Corrector:
    """An untrained corrector for ``search``: Whisper's protects the content words
    (:func:`~apprentice.speech.correction.content_words`), since Whisper writes any English
    and its training voices are few; pocketsphinx's searches only ever give domain sentences,
    and their correctors are as the shipped ones were trained."""
    return Corrector(protected=content_words() if search == "whisper" else frozenset())


def _log_to_stderr() -> None:
    """How this command logs (in the main process, and in its workers, which start bare)."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")


def _fit_corrector(task) -> tuple[str, Path]:
    """Fit and save one corrector (runs in a worker process of :func:`train_correctors`)."""
    search, examples, voices, models, path = task
    t0 = time.perf_counter()
    corrector = new_corrector(search).fit(examples, models.language_model(), groups=voices)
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
        batches = (
            record(whisper_training_items(seed=seed, voices=voices), ("whisper",), models,
                   seed=seed, jobs=args.jobs)
            for voices, seed in WHISPER_BATCHES
        )  # fmt: skip
        n = write_jsonl(itertools.chain.from_iterable(batches), data)
        log.info("wrote %d records to %s", n, data)
    records = read_jsonl(data)
    examples = [(nbest_texts(r, "whisper"), r["reference"]) for r in records]
    voices = [voice_of(r["speaker"]) for r in records]
    _fit_corrector(("whisper", examples, voices, models, corrector_path("whisper", args.out)))
    print_confidence_sweep(records, models)
    return 0


#: Folds of the cross-validated calibration (whole voices each).
CALIBRATION_FOLDS = 4


def cross_validated_cases(records: list[dict], models: DomainModels,
                          folds: int = CALIBRATION_FOLDS) -> list:  # fmt: skip
    """Every training record read by a Whisper pipeline whose corrector was trained on the
    *other* voices only (``folds`` groups of whole voices in turn): one
    :class:`~apprentice.speech.agreement.Case` per record, so that the agreement rule's
    thresholds are chosen on voices the corrector has not heard."""
    from apprentice.speech.calibration import cases_of
    from apprentice.speech.pipeline import SpeechPipeline

    voices = sorted({voice_of(r["speaker"]) for r in records})
    fold_of = {v: k % folds for k, v in enumerate(voices)}
    out: list = [None] * len(records)
    for fold in range(folds):
        train = [r for r in records if fold_of[voice_of(r["speaker"])] != fold]
        corrector = new_corrector("whisper").fit(
            [(nbest_texts(r, "whisper"), r["reference"]) for r in train],
            models.language_model(),
            groups=[voice_of(r["speaker"]) for r in train],
        )
        pipeline = SpeechPipeline(search="whisper", models=models, trained=corrector)
        held = [i for i, r in enumerate(records) if fold_of[voice_of(r["speaker"])] == fold]
        for i, case in zip(held, cases_of([records[i] for i in held], pipeline), strict=True):
            out[i] = case
        log.info("calibration fold %d of %d: %d records", fold + 1, folds, len(held))
    return out


def print_confidence_sweep(records: list[dict], models: DomainModels) -> None:
    """Intent+slot accuracy, refusals and confident wrong commands on the training voices,
    cross-validated by voice (:func:`cross_validated_cases`), for the settings of
    :data:`apprentice.speech.calibration.SWEEP` (its frontier): with the development family's
    sweep (``apprentice speech-bench --records FILE --sweep``), how
    :data:`~apprentice.speech.pipeline.WHISPER_RULE` was chosen."""
    from apprentice.speech.calibration import print_sweep, sweep

    cases = cross_validated_cases(records, models)
    print_sweep(sweep(cases), "training voices, cross-validated by voice")


#: Whisper's training n-best lists (in ``data/speech``).
WHISPER_DATA = "whisper_nbest.jsonl"


if __name__ == "__main__":
    sys.exit(main())
