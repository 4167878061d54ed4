"""Speaker enrolment: an MLLR transform of the acoustic model for one operator.

The operator reads the enrolment prompts (:func:`prompts`) once. :func:`enrol` estimates from
those recordings one maximum-likelihood linear regression transform of the Gaussian means of
pocketsphinx's acoustic model (Leggetter & Woodland 1995), one affine map per feature stream
(cepstra, deltas, delta-deltas),

.. math:: \\hat\\mu = A \\mu + b, \\qquad A: 13 \\times 13, \\quad b: 13

with sphinxtrain's ``bw`` (Baum-Welch occupation statistics of the prompts, forced through
their transcripts) and ``mllr_solve``; ``Recogniser(mllr=FILE)`` applies it when decoding. A
global transform has 546 parameters, so about thirty sentences are enough, and it moves every
Gaussian, seen in the prompts or not.

The tools are Debian's: ``sphinxtrain`` (``bw``, ``mllr_solve``), ``sphinxbase-utils``
(``sphinx_fe``) and ``pocketsphinx`` (``pocketsphinx_mdef_convert``). They are needed to enrol,
not to recognise. sphinxtrain reads a model's mixture weights as floats, which pocketsphinx's
wheel ships only quantised (``sendump``); :func:`training_model` writes them back out.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import struct
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from apprentice.fileio import replacing
from apprentice.speech import audio
from apprentice.speech.domain import DomainModels, operator_sentences, variant_sentences
from apprentice.speech.g2p import cmu_pronunciations
from apprentice.speech.tts import write_wav

log = logging.getLogger(__name__)

#: The tools enrolment runs, and the Debian package of each.
TOOLS = {
    "sphinx_fe": "sphinxbase-utils",
    "bw": "sphinxtrain",
    "mllr_solve": "sphinxtrain",
    "pocketsphinx_mdef_convert": "pocketsphinx",
}
#: Where Debian's sphinxtrain puts its programs (not on PATH).
SPHINXTRAIN_DIR = Path("/usr/lib/sphinxtrain")
#: Prompts read by default, and the fewest recordings a transform is estimated from.
N_PROMPTS = 30
MIN_RECORDINGS = 10
#: Draw of the prompts from the NLU grammar (fixed: the same prompts for every operator).
PROMPT_SEED = 7


class EnrolmentError(RuntimeError):
    """Enrolment could not be done; the message says what to do."""


@dataclass(frozen=True)
class Enrolment:
    """What :func:`enrol` did.

    Attributes
    ----------
    path : Path
        The MLLR transform written.
    n_recordings : int
        Recordings given.
    rejected : tuple of int
        Recordings (numbered from 1) left out because they did not sound like their sentence.
    audio_s : float
        Duration of the recordings used, in seconds.
    """

    path: Path
    n_recordings: int
    rejected: tuple[int, ...]
    audio_s: float


def prompts(n: int = N_PROMPTS) -> list[str]:
    """``n`` enrolment sentences (spoken form, 4-14 words) drawn from the NLU grammar, none of
    them an operator sentence; the same list every time."""
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"the number of prompts must be a positive int, got {n!r}")
    size = 8 * n  # a larger sample starts with a smaller one, so a prompt keeps its number
    while True:
        pool = variant_sentences(size, PROMPT_SEED, exclude=operator_sentences())
        long = [s for s in pool if len(s.split()) >= 4]
        if len(long) >= n or len(pool) < size:  # enough, or the grammar has no more
            return long[:n]
        size *= 2


def find_tool(name: str) -> str:
    """Path of one of :data:`TOOLS`; raises :class:`EnrolmentError` naming its package."""
    found = shutil.which(name) or (
        str(SPHINXTRAIN_DIR / name) if (SPHINXTRAIN_DIR / name).is_file() else None
    )
    if found is None:
        raise EnrolmentError(
            f"speaker enrolment needs {name!r}: apt-get install {TOOLS[name]} "
            "(scripts/setup.sh installs it)"
        )
    return found


def read_sendump(path: str | os.PathLike) -> np.ndarray:
    """Mixture weights from pocketsphinx's quantised ``sendump`` file.

    The file holds, after a header of strings, ``-log_{1.0001} w >> 10`` as one byte per
    (feature stream, codeword, senone).

    Returns
    -------
    ndarray, shape (n_senones, n_streams, n_codewords)
        Weights, each (senone, stream) row summing to one.
    """
    data = Path(path).read_bytes()
    offset, header = 0, []
    while True:
        (length,) = struct.unpack_from("<i", data, offset)
        offset += 4
        if length == 0:
            break
        header.append(data[offset : offset + length].rstrip(b"\0").decode("ascii", "replace"))
        offset += length
    streams = next((int(h.split()[1]) for h in header if h.startswith("feature_count")), None)
    if streams is None:
        raise ValueError(f"{path}: no feature_count in the sendump header")
    codewords, senones = struct.unpack_from("<ii", data, offset)
    offset += 8
    if len(data) - offset != streams * codewords * senones:
        raise ValueError(f"{path}: expected {streams}x{codewords}x{senones} bytes of weights")
    q = np.frombuffer(data, np.uint8, offset=offset).reshape(streams, codewords, senones)
    w = np.power(1.0001, -q.astype(np.float64) * 1024)
    w /= w.sum(axis=1, keepdims=True)
    return np.ascontiguousarray(w.transpose(2, 0, 1))


def write_mixture_weights(weights: np.ndarray, path: str | os.PathLike) -> None:
    """Write weights, shape (n_senones, n_streams, n_codewords), as sphinxtrain's s3 binary
    ``mixture_weights`` (header, byte-order mark, the three sizes, their product, float32)."""
    head = b"s3\nversion 1.0\n"
    head += b" " * (-(len(head) + len(b"endhdr\n")) % 4) + b"endhdr\n"
    with open(path, "wb") as fh:
        fh.write(head + struct.pack("<I", 0x11223344))
        fh.write(struct.pack("<4i", *weights.shape, weights.size))
        fh.write(weights.astype("<f4").tobytes())


def training_model(directory: Path) -> Path:
    """A copy of pocketsphinx's acoustic model sphinxtrain can read, in ``directory``: links
    to its parameters, a text model definition and float mixture weights."""
    from pocketsphinx import get_model_path

    source = Path(get_model_path("en-us/en-us"))
    directory.mkdir(parents=True, exist_ok=True)
    for name in ("feat.params", "means", "variances", "transition_matrices", "noisedict"):
        (directory / name).symlink_to(source / name)
    _run([find_tool("pocketsphinx_mdef_convert"), "-text", str(source / "mdef"),
          str(directory / "mdef.txt")])  # fmt: skip
    write_mixture_weights(read_sendump(source / "sendump"), directory / "mixture_weights")
    return directory


def dictionary(sentences: Sequence[str], models: DomainModels) -> str:
    """Pronunciation dictionary of the words of ``sentences``: the CMU dictionary's (with its
    alternatives), else those ``models`` added; :class:`EnrolmentError` names a word without."""
    wanted = {w for s in sentences for w in s.split()}
    entries = cmu_pronunciations(wanted)
    for word, phones in models.extra_words().items():
        if word in wanted and word not in entries:
            entries[word] = [phones]
    missing = sorted(wanted - entries.keys())
    if missing:
        raise EnrolmentError(f"no pronunciation for {', '.join(map(repr, missing))}")
    return "".join(f"{word}{f'({k + 1})' if k else ''} {phones}\n"
                   for word in sorted(entries)
                   for k, phones in enumerate(entries[word]))  # fmt: skip


def enrol(
    recordings: Sequence[tuple[np.ndarray, int, str]],
    out: str | os.PathLike,
    dither_dbfs: float = -60.0,
) -> Enrolment:
    """Estimate an operator's MLLR transform from recordings of known sentences.

    Parameters
    ----------
    recordings : sequence of (ndarray, int, str)
        Samples (shape (n,) or (n, channels)), sample rate in Hz, and the sentence read (spoken
        form: lower-case words, numbers as words), at least :data:`MIN_RECORDINGS` of them.
    out : path
        Where to write the transform (replaced only when the estimation succeeded).
    dither_dbfs : float
        The recogniser's dither, applied here too so that the features match.

    Returns
    -------
    Enrolment

    Raises
    ------
    EnrolmentError
        Too few recordings (before or after leaving out the ones that do not sound like their
        sentence), a silent one, a sentence not in spoken form, or a missing tool (the message
        names its Debian package).
    """
    from apprentice.speech.asr import Recogniser

    if len(recordings) < MIN_RECORDINGS:
        raise EnrolmentError(
            f"enrolment needs at least {MIN_RECORDINGS} recordings, got {len(recordings)}"
        )
    texts = []
    for k, (_, _, text) in enumerate(recordings):
        if not re.fullmatch(r"[a-z']+( [a-z']+)*", text):
            raise EnrolmentError(
                f"recording {k + 1}: the sentence must be lower-case words separated by single "
                f"spaces (spoken form), got {text!r}"
            )
        texts.append(text)
    tools = {name: find_tool(name) for name in TOOLS}
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="apprentice-enrol-") as tmp:
        work = Path(tmp)
        # the grammar's models also pronounce the words the CMU dictionary lacks
        models = DomainModels.build(work / "check", texts, texts)
        kept, rejected = _matching(recordings, Recogniser(models, dither_dbfs=dither_dbfs))
        if len(kept) < MIN_RECORDINGS:
            raise EnrolmentError(
                f"only {len(kept)} of {len(recordings)} recordings sound like their sentences "
                f"(at least {MIN_RECORDINGS} are needed); left out: {rejected}"
            )
        rng = np.random.default_rng(0)
        (work / "wav").mkdir()
        for k, (mono, _) in enumerate(kept):
            write_wav(work / "wav" / f"u{k:03d}.wav", audio.dither(mono, dither_dbfs, rng),
                      audio.TARGET_RATE)  # fmt: skip
        _estimate([text for _, text in kept], models, work, tools, out)
    audio_s = sum(mono.size for mono, _ in kept) / audio.TARGET_RATE
    log.info("enrolled from %d of %d recordings (%.0f s): %s",
             len(kept), len(recordings), audio_s, out)  # fmt: skip
    return Enrolment(out, len(recordings), tuple(rejected), audio_s)


def _matching(recordings, check) -> tuple[list[tuple[np.ndarray, str]], list[int]]:
    """The recordings, as 16 kHz mono, whose sentence is in their 10-best list when decoded
    with a grammar of the sentences read (``check``), and the numbers (from 1) of the others.
    ``bw`` forces any audio through any transcript, with likelihoods that hardly differ, so a
    misread or a wrong file must be caught before."""
    kept, rejected = [], []
    for k, (samples, rate, text) in enumerate(recordings):
        try:
            mono = audio.to_mono_16k(samples, rate)
        except ValueError as exc:
            raise EnrolmentError(f"recording {k + 1}: {exc}") from exc
        if audio.levels(mono).silent:
            raise EnrolmentError(f"recording {k + 1} ({text!r}) is silent or too short")
        heard = [h.text for h in check.recognise(mono, audio.TARGET_RATE).nbest]
        if text in heard:
            kept.append((mono, text))
        else:
            log.warning("recording %d left out: %r was heard as %r", k + 1, text,
                        heard[0] if heard else "nothing")  # fmt: skip
            rejected.append(k + 1)
    return kept, rejected


def _estimate(texts: list[str], models: DomainModels, work: Path, tools: dict[str, str],
              out: Path) -> None:  # fmt: skip
    """Features, Baum-Welch statistics and the MLLR transform of ``work/wav/uNNN.wav`` (one
    per sentence of ``texts``), written to ``out`` only when every step succeeded."""
    hmm = training_model(work / "hmm")
    ids = [f"u{k:03d}" for k in range(len(texts))]
    (work / "mfc").mkdir()
    (work / "acc").mkdir()
    (work / "ids").write_text("".join(i + "\n" for i in ids))
    (work / "transcripts").write_text(
        "".join(f"<s> {t} </s> ({i})\n" for t, i in zip(texts, ids, strict=True))
    )
    (work / "dict").write_text(dictionary(texts, models))
    _run([tools["sphinx_fe"], "-argfile", str(hmm / "feat.params"), "-samprate", "16000",
          "-c", str(work / "ids"), "-di", str(work / "wav"), "-do", str(work / "mfc"),
          "-ei", "wav", "-eo", "mfc", "-mswav", "yes"])  # fmt: skip
    _run([tools["bw"], "-hmmdir", str(hmm), "-moddeffn", str(hmm / "mdef.txt"),
          "-ts2cbfn", ".ptm.", *_feature_params(hmm / "feat.params"),
          "-dictfn", str(work / "dict"), "-fdictfn", str(hmm / "noisedict"),
          "-ctlfn", str(work / "ids"), "-lsnfn", str(work / "transcripts"),
          "-cepdir", str(work / "mfc"), "-accumdir", str(work / "acc")])  # fmt: skip
    with replacing(out) as tmp_out:
        _run([tools["mllr_solve"], "-meanfn", str(hmm / "means"),
              "-varfn", str(hmm / "variances"), "-outmllrfn", str(tmp_out),
              "-accumdir", str(work / "acc")])  # fmt: skip


def enrol_synthetic_voices(voices: Sequence[str], directory: Path, seed: int) -> dict[str, Path]:
    """Speaker transforms of espeak-ng voices, each from the prompts read once with the
    speed, pitch and noise of ``draw_speakers(voices, 1, seed)``; voice -> file in
    ``directory``."""
    from apprentice.speech.tts import Synthesiser
    from apprentice.speech.voices import draw_speakers, render

    synth = Synthesiser()
    out = {}
    for k, speaker in enumerate(draw_speakers(tuple(voices), 1, seed)):
        rng = np.random.default_rng((seed, k))
        recordings = [(render(s, speaker, synth, rng), audio.TARGET_RATE, s) for s in prompts()]
        done = enrol(recordings, directory / f"{speaker.voice.name}.mllr")
        log.info("enrolled %s (%d prompts, %d left out)", speaker.label, done.n_recordings,
                 len(done.rejected))  # fmt: skip
        out[speaker.voice.name] = done.path
    return out


def _feature_params(path: Path) -> list[str]:
    """The options of the model's ``feat.params`` that ``bw`` takes (feature type and
    normalisation), as an argument list."""
    keep = {"-feat", "-svspec", "-agc", "-cmn", "-varnorm"}
    args = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] in keep:
            args += parts
    return args


def _run(command: list[str]) -> str:
    """Run a tool; its log (stderr and stdout) on success, :class:`EnrolmentError` with the
    log's tail on failure."""
    proc = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False)
    output = proc.stderr + proc.stdout
    if proc.returncode != 0:
        tail = "\n".join(output.strip().splitlines()[-5:])
        raise EnrolmentError(f"{Path(command[0]).name} failed (exit {proc.returncode}):\n{tail}")
    return output
