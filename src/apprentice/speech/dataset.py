"""Speech data made for real: domain sentences spoken by espeak-ng voices, decoded to n-best lists.

Each record of a data set is one utterance: the reference sentence, the speaker, its duration, and
for every search of the recogniser the n-best list and the decoding time. Records are stored as
JSON lines (``data/speech/train_nbest.jsonl``).

Sentences: the operator sentences of :func:`apprentice.dialogue.nlu.corpus.operator_sentences`, and
*variants* drawn from the NLU grammar (:func:`apprentice.dialogue.nlu.corpus.generate_utterances`,
spoken form). Training uses :data:`~apprentice.speech.voices.TRAIN_VOICES` only, the test set
:data:`~apprentice.speech.voices.TEST_VOICES` only.
"""

from __future__ import annotations

import json
import logging
import multiprocessing
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from apprentice.fileio import replacing
from apprentice.speech.asr import ENROLLED, Recogniser
from apprentice.speech.domain import (
    N_GRAMMAR_VARIANTS,
    N_LM_VARIANTS,
    DomainModels,
    corpus_sentences,
    operator_sentences,
    variant_sentences,
)
from apprentice.speech.tts import Synthesiser
from apprentice.speech.voices import (
    TEST_VOICES,
    TRAIN_VOICES,
    Speaker,
    draw_speakers,
    render,
    voice_of,
)
from apprentice.speech.whisper import RECOGNISER_MODELS

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Item:
    """One utterance to record: a reference sentence (spoken form) and who says it."""

    reference: str
    speaker: Speaker
    kind: str  # "operator", "variant" (in the domain sentences), "unseen" or "paraphrase"
    #: the hand-labelled NLU frame (``{"intent", "slots"}``) of a paraphrase; None: the NLU's
    #: frame of the reference is the gold one
    frame: dict | None = None


def training_items(repetitions: int = 2, n_variants: int = 30, seed: int = 0) -> list[Item]:
    """The corrector's training utterances: every operator sentence ``repetitions`` times by each
    of :data:`TRAIN_VOICES` (speed, pitch and noise drawn anew each time), and ``n_variants``
    variants of the command grammar plus ``n_variants`` of the n-gram model only, once by each
    voice."""
    ops = operator_sentences()
    grammar = corpus_sentences(N_GRAMMAR_VARIANTS)
    lm_only = corpus_sentences(N_LM_VARIANTS)[len(grammar) :]
    variants = grammar[len(ops) :][:n_variants] + lm_only[:n_variants]
    speakers = draw_speakers(TRAIN_VOICES, repetitions, seed)
    items = [Item(s, sp, "operator") for sp in speakers for s in ops]
    once = speakers[::repetitions]
    items += [Item(s, sp, "variant") for sp in once for s in variants]
    return items


#: The batches of Whisper's training utterances (:func:`whisper_training_items`): the voices
#: and the seed of their speeds, pitches and room noise. The first batch (every fourth training
#: voice) was recorded first; the second (eight more training voices, every second speed/pitch
#: drawn anew) was added for the corrector's phrase table and the refusal's calibration.
WHISPER_BATCHES: tuple[tuple[tuple[str, ...], int], ...] = (
    (TRAIN_VOICES[::4], 0),
    (TRAIN_VOICES[1::4] + TRAIN_VOICES[2::4], 1),
)


def whisper_training_items(n_variants: int = 30, seed: int = 0,
                           voices: Sequence[str] = TRAIN_VOICES[::4]) -> list[Item]:  # fmt: skip
    """The Whisper corrector's training utterances of one batch (:data:`WHISPER_BATCHES`):
    every operator sentence and ``n_variants`` command-grammar variants once by each of
    ``voices``, each utterance in one of the benchmark's conditions
    (:data:`apprentice.speech.conditions.CONDITIONS`, in turn), at a speed and pitch drawn for
    each voice from ``seed``."""
    from apprentice.speech.conditions import CONDITIONS

    ops = operator_sentences()
    variants = corpus_sentences(N_GRAMMAR_VARIANTS)[len(ops) :][:n_variants]
    items = []
    for k, sp in enumerate(draw_speakers(tuple(voices), 1, seed)):
        for j, s in enumerate(ops + variants):
            condition = CONDITIONS[(k + j + seed) % len(CONDITIONS)]
            speaker = Speaker(sp.voice, sp.snr_db, sp.gain_db, condition)
            items.append(Item(s, speaker, "operator" if j < len(ops) else "variant"))
    return items


def test_items(n_variants: int = 30, seed: int = 1) -> list[Item]:
    """The benchmark's utterances, by :data:`TEST_VOICES` only: every operator sentence once by
    each voice, and ``n_variants`` *unseen* grammar sentences (in neither the grammar, the
    n-gram model nor the training data) once by each voice."""
    ops = operator_sentences()
    unseen = variant_sentences(n_variants, seed + 1000, exclude=corpus_sentences(N_LM_VARIANTS))
    speakers = draw_speakers(TEST_VOICES, 1, seed)
    return [Item(s, sp, "operator") for sp in speakers for s in ops] + [
        Item(s, sp, "unseen") for sp in speakers for s in unseen
    ]


#: Utterances per work unit of :func:`record`; unit ``k``'s room noise is seeded by
#: ``(seed, k)``, so the records do not depend on how many processes make them.
CHUNK = 20


def record(
    items: Sequence[Item],
    searches: Sequence[str],
    models: DomainModels | None = None,
    seed: int = 0,
    jobs: int = 1,
    progress: bool = True,
    transforms: Mapping[str, str | os.PathLike[str]] | None = None,
) -> Iterator[dict]:
    """Speak and decode ``items``; yields one JSON-ready record per item, in order.

    Parameters
    ----------
    items : sequence of Item
    searches : sequence of str
        Recogniser searches to decode every utterance with; ``"<search>+mllr"`` (see
        :data:`ENROLLED`) decodes it with the speaker transform of its voice.
    models : DomainModels, optional
        Defaults to :meth:`DomainModels.default`.
    seed : int
        Seed of the room noise.
    jobs : int
        Worker processes (each loads its own synthesiser and recogniser).
    progress : bool
        Show a tqdm progress bar.
    transforms : mapping of str to path, optional
        Speaker transforms by voice (:func:`apprentice.speech.enrol.enrol`), needed for every
        voice of ``items`` when a search is an enrolled one.
    """
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive int, got {jobs!r}")
    models = models or DomainModels.default()
    transforms = {voice: str(path) for voice, path in (transforms or {}).items()}
    if any(s.endswith(ENROLLED) for s in searches):
        missing = {voice_of(item.speaker.label) for item in items} - transforms.keys()
        if missing:
            raise ValueError(f"enrolled searches need a speaker transform for {sorted(missing)}")
    units = [
        (models, tuple(searches), items[i : i + CHUNK], (seed, i // CHUNK), transforms)
        for i in range(0, len(items), CHUNK)
    ]
    with ExitStack() as stack:
        bar = stack.enter_context(
            tqdm(total=len(items), desc="speak+decode", unit="utt", disable=not progress)
        )
        results: Iterator[list[dict]]
        if jobs == 1:
            results = map(_record_unit, units)
        else:
            context = multiprocessing.get_context("spawn")
            pool = stack.enter_context(ProcessPoolExecutor(jobs, mp_context=context))
            results = pool.map(_record_unit, units)
        for records in results:
            bar.update(len(records))
            yield from records


_WORKERS: dict[tuple[Path, str | None], tuple[Synthesiser, Recogniser]] = {}
_WHISPER: dict = {}


def _whisper(name: str = "tiny.en"):
    """This process's Whisper recogniser of model ``name`` (one CPU thread: the workers share
    the cores)."""
    if name not in _WHISPER:
        from apprentice.speech.whisper import WhisperRecogniser

        _WHISPER[name] = WhisperRecogniser(name=name, threads=1)
    return _WHISPER[name]


def _worker(models: DomainModels, mllr: str | None = None) -> tuple[Synthesiser, Recogniser]:
    """This process's synthesiser and recogniser for ``models`` (and a speaker transform)."""
    key = (models.directory, mllr)
    if key not in _WORKERS:
        _WORKERS[key] = (Synthesiser(), Recogniser(models, mllr=mllr))
    return _WORKERS[key]


def _record_unit(unit) -> list[dict]:
    """Records of one work unit of :func:`record` (runs in a worker process)."""
    models, searches, items, seed, transforms = unit
    synth, recogniser = _worker(models)
    rng = np.random.default_rng(seed)
    out = []
    for item in items:
        samples = render(item.reference, item.speaker, synth, rng)
        rec = {
            "reference": item.reference,
            "speaker": item.speaker.label,
            "kind": item.kind,
            "duration_s": round(samples.size / 16000, 3),
            "searches": {},
        }
        if item.frame is not None:
            rec["frame"] = item.frame
        for name in searches:
            search = name.removesuffix(ENROLLED)
            decoder = recogniser
            if search in RECOGNISER_MODELS:  # "whisper", "whisper-base"
                decoder, search = _whisper(RECOGNISER_MODELS[search]), "whisper"
            elif search != name:
                decoder = _worker(models, transforms[voice_of(item.speaker.label)])[1]
            result = decoder.recognise(samples, 16000, search=search)
            rec["searches"][name] = {
                "nbest": [[h.text, round(h.score, 3)] for h in result.nbest],
                "decode_s": round(result.decode_s, 4),
                "cpu_s": round(result.decode_cpu_s, 4),
            }
        out.append(rec)
    return out


def write_jsonl(records: Iterable[dict], path: str | os.PathLike) -> int:
    """Write records as JSON lines (atomically); returns how many."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = 0
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        for rec in records:
            fh.write(json.dumps(rec) + "\n")
            n += 1
    return n


def read_jsonl(path: str | os.PathLike) -> list[dict]:
    """Read records written by :func:`write_jsonl`."""
    if not os.path.exists(path):
        raise FileNotFoundError(
            f"{path} does not exist: generate it with "
            "'nice python -m apprentice.speech.train --generate' (see data/speech/README.md)"
        )
    with open(path, encoding="utf-8") as fh:
        return [json.loads(line) for line in fh if line.strip()]
