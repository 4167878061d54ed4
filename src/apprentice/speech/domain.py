"""The recogniser's domain models, generated from the NLU's corpus (never written by hand).

:func:`corpus_sentences` takes the operator sentences and a sample of the sentences the NLU grammar
generates (:mod:`apprentice.dialogue.nlu.corpus`), in spoken form: a narrow set (operator sentences
and :data:`N_GRAMMAR_VARIANTS` variants) for the command grammar and a broad one
(:data:`N_LM_VARIANTS` variants) for the n-gram model. (The corpus also offers the whole template
grammar as JSGF, :func:`apprentice.dialogue.nlu.corpus.jsgf`; measured on 30 operator sentences it
gave 33 % WER at a CPU real-time factor of 3.3, against 5 % and 0.3 for a sentence grammar, so
it is not used.) From them :meth:`DomainModels.build` writes into one directory:

``domain.jsgf``
    a grammar accepting exactly the narrow set (:func:`apprentice.speech.jsgf.sentences_to_jsgf`);
``domain.arpa``
    a Witten-Bell trigram model of the broad set (:class:`apprentice.speech.ngram.WittenBellLM`);
``sentences.txt``, ``lm_sentences.txt``
    the two sets;
``manifest.json``
    pronunciations (from espeak-ng's rules) of the words the CMU dictionary lacks, and a
    fingerprint of the NLU corpus (:func:`corpus_fingerprint`), so that stale models are
    noticed and rebuilt (:meth:`DomainModels.at`; :meth:`DomainModels.default` rebuilds them in
    the per-user directory, never in the project's data).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

from apprentice.fileio import write_text_atomic as _write
from apprentice.speech.g2p import out_of_vocabulary
from apprentice.speech.jsgf import sentences_to_jsgf
from apprentice.speech.ngram import WittenBellLM
from apprentice.speech.text import spoken

if TYPE_CHECKING:
    from apprentice.dialogue.vocabulary import Vocabulary

log = logging.getLogger(__name__)

#: Where the project keeps its speech data and models.
DATA_DIR = Path(__file__).resolve().parents[3] / "data" / "speech"
#: How many distinct grammar-generated sentences join the operator sentences in the command
#: grammar. More cover more phrasings but slow the grammar search down (CPU real-time factor 0.03
#: with none, 0.08 with 300, 0.19 with 1000) and make commands easier to confuse.
N_GRAMMAR_VARIANTS = 300
#: ... and in the n-gram model. On the test voices, 300 variants gave 11.7 % WER on operator
#: sentences and 42 % on unseen grammar sentences; 1500 gave 15.5 % and 17.9 %; 5000 14.3 % and
#: 15.8 %. The grammar covers the operator sentences, so the n-gram model is made broad.
N_LM_VARIANTS = 3000


def operator_sentences() -> list[str]:
    """The NLU's operator sentences in spoken form, without duplicates."""
    from apprentice.dialogue.nlu import corpus

    return list(dict.fromkeys(spoken(s) for s in corpus.operator_sentences()))


#: words no sentence ends on (:func:`variant_sentences`)
_ARTICLES = frozenset({"the", "a", "an"})


def variant_sentences(n: int, seed: int, exclude: Iterable[str] = ()) -> list[str]:
    """``n`` distinct sentences (spoken form, at most 14 words) generated from the NLU grammar,
    none of them in ``exclude``, none ending on an article: a template's optional noun left out
    ("stop [the] [robot]" -> "stop the") makes a fragment, which the grammar search would then
    take for a whole sentence (its n-best lists hold such paths inside longer sentences)."""
    from apprentice.dialogue.nlu import corpus

    banned = set(exclude)
    out: dict[str, None] = {}
    for text, _ in corpus.generate_utterances(30 * n, seed, spoken=True):
        s = spoken(text)
        if s and s not in banned and len(s.split()) <= 14 and s.split()[-1] not in _ARTICLES:
            out[s] = None
            if len(out) == n:
                break
    return list(out)


def corpus_sentences(
    n_variants: int = N_GRAMMAR_VARIANTS, seed: int = 0, vocabulary: Vocabulary | None = None
) -> list[str]:
    """The domain's sentences: the operator sentences, then ``n_variants`` grammar variants
    (the first of a larger sample are those of a smaller one), then, if a ``vocabulary`` is
    given, its sentences naming every workpiece (those added to the knowledge base too)."""
    ops = operator_sentences()
    extra = [spoken(s) for s in vocabulary.sentences()] if vocabulary is not None else []
    return ops + variant_sentences(n_variants, seed, exclude=ops) + extra


def corpus_fingerprint() -> str:
    """SHA-256 of what the domain models are made from: the source of the NLU corpus, lexicon,
    grammar and template modules, of the JSGF and n-gram writers and of the pronunciations,
    and the sample sizes. Cheap to compute (generating the sentences takes seconds), it tells
    whether built models are stale."""
    import importlib
    import inspect

    h = hashlib.sha256(f"{N_GRAMMAR_VARIANTS} {N_LM_VARIANTS}".encode())
    for name in (
        "dialogue.nlu.corpus",
        "dialogue.lexicon",
        "dialogue.nlu.grammar",
        "dialogue.nlu.template",
        "speech.jsgf",
        "speech.ngram",
        "speech.g2p",
    ):
        module = importlib.import_module(f"apprentice.{name}")
        h.update(Path(inspect.getfile(module)).read_bytes())
    return h.hexdigest()


@dataclass(frozen=True)
class DomainModels:
    """A directory holding the grammar, the language model and the added words (see above)."""

    directory: Path

    @property
    def jsgf(self) -> Path:
        """The JSGF grammar."""
        return self.directory / "domain.jsgf"

    @property
    def arpa(self) -> Path:
        """The ARPA trigram language model."""
        return self.directory / "domain.arpa"

    @property
    def manifest(self) -> dict:
        """The build manifest (fingerprint, sentence count, added words)."""
        path = self.directory / "manifest.json"
        if not path.exists():
            raise FileNotFoundError(
                f"no domain models in {self.directory}: build them with "
                "DomainModels.default() (python -m apprentice.speech.train does)"
            )
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)

    def extra_words(self) -> dict[str, str]:
        """Words missing from the CMU dictionary -> their ARPAbet pronunciation."""
        return dict(self.manifest["oov"])

    def language_model(self) -> WittenBellLM:
        """The domain trigram model, fitted again from the stored n-gram sentences."""
        return WittenBellLM(3).fit(s.split() for s in self.sentences("lm"))

    @cached_property
    def accepted(self) -> frozenset[str]:
        """The sentences the command grammar accepts (read once)."""
        return frozenset(self.sentences("grammar"))

    def sentences(self, which: str = "grammar") -> list[str]:
        """The sentences (spoken form) of the grammar (``"grammar"``) or the n-gram model
        (``"lm"``)."""
        name = {"grammar": "sentences.txt", "lm": "lm_sentences.txt"}[which]
        return (self.directory / name).read_text(encoding="utf-8").splitlines()

    @classmethod
    def build(
        cls, directory: str | os.PathLike, sentences: list[str], lm_sentences: list[str]
    ) -> DomainModels:
        """Write the grammar of ``sentences``, the language model of ``lm_sentences`` (both
        spoken form) and the manifest."""
        if not sentences or not lm_sentences:
            raise ValueError("DomainModels.build needs at least one sentence for each model")
        models = cls(Path(directory))
        models.directory.mkdir(parents=True, exist_ok=True)
        tokens = [s.split() for s in sentences]
        lm_tokens = [s.split() for s in lm_sentences]
        _write(models.directory / "sentences.txt", "\n".join(sentences) + "\n")
        _write(models.directory / "lm_sentences.txt", "\n".join(lm_sentences) + "\n")
        _write(models.jsgf, sentences_to_jsgf(tokens))
        WittenBellLM(3).fit(lm_tokens).write_arpa(models.arpa)
        vocabulary = {w for t in tokens + lm_tokens for w in t}
        oov = out_of_vocabulary(vocabulary)
        manifest = {
            "fingerprint": corpus_fingerprint(),
            "n_sentences": len(sentences),
            "n_lm_sentences": len(lm_sentences),
            "n_words": len(vocabulary),
            "oov": oov,
        }
        _write(models.directory / "manifest.json", json.dumps(manifest, indent=1) + "\n")
        log.info("domain models: %d sentences, %d words (%d from espeak-ng rules) in %s",
                 len(sentences), len(vocabulary), len(oov), models.directory)  # fmt: skip
        return models

    def is_fresh(self) -> bool:
        """Whether the models here were built from the NLU corpus as it is now."""
        try:
            return self.manifest["fingerprint"] == corpus_fingerprint()
        except FileNotFoundError:
            return False

    @classmethod
    def at(cls, directory: str | os.PathLike) -> DomainModels:
        """The models in ``directory``, built there first if they are missing or stale."""
        models = cls(Path(directory))
        if not models.is_fresh():
            log.info("NLU corpus changed or models missing: building %s", models.directory)
            models = cls.build(
                models.directory,
                corpus_sentences(N_GRAMMAR_VARIANTS),
                corpus_sentences(N_LM_VARIANTS),
            )
        return models

    @classmethod
    def default(cls) -> DomainModels:
        """The project's models in ``data/speech/models``; when the NLU corpus has changed
        since they were built, models rebuilt in the per-user directory instead
        (``$APPRENTICE_HOME/speech-models``): the program does not write into its own data.
        ``python -m apprentice.speech.train`` rebuilds the shipped ones."""
        shipped = cls(DATA_DIR / "models")
        if shipped.is_fresh():
            return shipped
        from apprentice.home import default_home

        log.warning("the speech models in %s are older than the NLU corpus: using models "
                    "rebuilt in the per-user directory; the correctors were trained with the "
                    "old ones (python -m apprentice.speech.train --generate retrains them)",
                    shipped.directory)  # fmt: skip
        return cls.at(default_home() / "speech-models")
