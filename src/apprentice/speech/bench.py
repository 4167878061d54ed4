"""The figures of ``apprentice speech-bench`` (:mod:`apprentice.app.commands.speech_bench`).

Word error rate, sentence accuracy and intent+slot accuracy of every recognition stage over
decoded test records (:func:`evaluate`), the real-time factor (:func:`real_time_factors`), and
the front end's dither on clean speech framed by digital silence (:func:`dither_table`).
"""

from __future__ import annotations

import numpy as np

from apprentice.speech.agreement import frame_key

__all__ = ["STAGES", "dither_table", "evaluate", "real_time_factors"]

STAGES = ("raw 1-best", "oracle n-best", "corrected", "corrected+snapped")


def _frame_key(nlu, text: str) -> tuple:
    frame = nlu.parse(text).to_dict()
    return frame_key(frame["intent"], frame["slots"])


def evaluate(records: list[dict], search: str, pipeline, nlu) -> dict[str, dict[str, float]]:
    """Figures of every stage for one search over decoded test records.

    Returns
    -------
    dict
        stage -> {"wer", "sentence_acc", "intent_slot_acc"}.
    """
    from apprentice.speech.align import word_error_rate, word_errors
    from apprentice.speech.train import nbest_texts

    outputs: dict[str, list[str]] = {s: [] for s in STAGES}
    refs = [r["reference"] for r in records]
    for rec in records:
        nbest = nbest_texts(rec, search)
        ref = rec["reference"].split()
        outputs["raw 1-best"].append(nbest[0] if nbest else "")
        oracle = min(nbest, key=lambda h: word_errors(h.split(), ref)) if nbest else ""
        outputs["oracle n-best"].append(oracle)
        corrected, final, _ = pipeline.post_process(nbest)
        outputs["corrected"].append(corrected)
        outputs["corrected+snapped"].append(final)
    gold = [_frame_key(nlu, r) for r in refs]
    out = {}
    for stage, hyps in outputs.items():
        pairs = list(zip(hyps, refs, strict=True))
        out[stage] = {
            "wer": word_error_rate([(h.split(), r.split()) for h, r in pairs]),
            "sentence_acc": float(np.mean([h == r for h, r in pairs])),
            "intent_slot_acc": float(
                np.mean([_frame_key(nlu, h) == g for h, g in zip(hyps, gold, strict=True)])
            ),
        }
    return out


def real_time_factors(records: list[dict]) -> dict[str, dict[str, float]]:
    """CPU and wall-clock real-time factor per search from decoded records."""
    audio_s = sum(r["duration_s"] for r in records)
    out = {}
    for search in ("grammar", "lm"):
        out[search] = {
            key: sum(r["searches"][search][field] for r in records) / audio_s
            for key, field in (("cpu", "cpu_s"), ("wall", "decode_s"))
        }
    out["both"] = {k: out["grammar"][k] + out["lm"][k] for k in ("wall", "cpu")}
    return out


def dither_table(n: int = 20) -> dict[str, dict[str, float]]:
    """WER with and without the -60 dBFS dither on clean speech framed by exact zeros."""
    from apprentice.speech.align import word_error_rate
    from apprentice.speech.asr import Recogniser
    from apprentice.speech.audio import to_mono_16k
    from apprentice.speech.domain import operator_sentences
    from apprentice.speech.tts import Synthesiser, Voice
    from apprentice.speech.voices import TEST_VOICES

    synth = Synthesiser()
    sentences = operator_sentences()[:n]
    clips = []
    for k, s in enumerate(sentences):
        x, rate = synth.synthesise(s, Voice(TEST_VOICES[k % len(TEST_VOICES)]))
        silence = np.zeros(8000, np.float32)
        clips.append((s, np.concatenate([silence, to_mono_16k(x, rate), silence])))
    out: dict[str, dict[str, float]] = {}
    for label, level in (("dither -60 dBFS", -60.0), ("no dither", None)):
        rec = Recogniser(dither_dbfs=level)
        out[label] = {}
        for search in ("grammar", "lm"):
            pairs = [(rec.recognise(x, 16000, search).text.split(), s.split()) for s, x in clips]
            out[label][search] = word_error_rate(pairs)
    return out
