"""Pronunciations for the recogniser: the CMU dictionary, and espeak-ng's letter-to-sound rules
for words it does not know.

Out-of-vocabulary domain words (``workpiece``, ``iiwa``) get their phonemes from espeak-ng
(``espeak-ng -q --ipa -v en-us WORD``), which are mapped from IPA onto the 39 ARPAbet phones of
pocketsphinx's US English acoustic model.
"""

from __future__ import annotations

import logging
import os
import re
import subprocess
from collections.abc import Iterable

from pocketsphinx import get_model_path

from apprentice.speech.tts import find_espeak

log = logging.getLogger(__name__)

#: IPA (as espeak-ng writes it for en-us) -> ARPAbet. Longest match first.
_IPA_TO_ARPABET: dict[str, str] = {
    "aɪɚ": "AY ER", "aʊɚ": "AW ER", "ɑːɹ": "AA R", "ɔːɹ": "AO R", "oːɹ": "AO R", "ɪɹ": "IH R",
    "ɛɹ": "EH R", "ʊɹ": "UH R", "eɪ": "EY", "aɪ": "AY", "aʊ": "AW", "oʊ": "OW", "əʊ": "OW",
    "ɔɪ": "OY", "tʃ": "CH", "dʒ": "JH", "ɑː": "AA", "ɔː": "AO", "ɜː": "ER", "iː": "IY", "uː": "UW",
    "l̩": "AH L", "n̩": "AH N", "m̩": "AH M", "ɑ": "AA", "ɒ": "AA", "æ": "AE", "a": "AE", "ʌ": "AH",
    "ə": "AH", "ɐ": "AH", "ɚ": "ER", "ɝ": "ER", "ɔ": "AO", "ɛ": "EH", "e": "EH", "ɪ": "IH",
    "ᵻ": "IH", "i": "IY", "o": "OW", "ʊ": "UH", "u": "UW", "b": "B", "d": "D", "f": "F", "ɡ": "G",
    "g": "G", "h": "HH", "k": "K", "l": "L", "m": "M", "n": "N", "ŋ": "NG", "p": "P", "ɹ": "R",
    "r": "R", "s": "S", "ʃ": "SH", "t": "T", "ɾ": "T", "ʔ": "T", "θ": "TH", "ð": "DH", "v": "V",
    "w": "W", "j": "Y", "z": "Z", "ʒ": "ZH", "x": "K", "ç": "HH",
}  # fmt: skip
_IGNORED = set("ˈˌː‖|.-_ \u0361\u032f")
_MAX_KEY = max(len(k) for k in _IPA_TO_ARPABET)


def ipa_to_arpabet(ipa: str) -> str:
    """Map an IPA string (espeak-ng's en-us output) to space-separated ARPAbet phones.

    Raises
    ------
    ValueError
        If a symbol has no ARPAbet equivalent (the message names it).
    """
    phones: list[str] = []
    i = 0
    while i < len(ipa):
        if ipa[i] in _IGNORED:
            i += 1
            continue
        for n in range(min(_MAX_KEY, len(ipa) - i), 0, -1):
            chunk = ipa[i : i + n]
            if chunk in _IPA_TO_ARPABET:
                phones.extend(_IPA_TO_ARPABET[chunk].split())
                i += n
                break
        else:
            raise ValueError(f"IPA symbol {ipa[i]!r} in {ipa!r} has no ARPAbet equivalent")
    if not phones:
        raise ValueError(f"IPA string {ipa!r} gives no phones")
    return " ".join(phones)


def espeak_pronunciation(word: str, binary: str | None = None) -> str:
    """ARPAbet pronunciation of ``word`` from espeak-ng's letter-to-sound rules."""
    if not re.fullmatch(r"[a-z']+", word):
        raise ValueError(f"word must be lower-case letters, got {word!r}")
    proc = subprocess.run(
        [find_espeak(binary), "-q", "--ipa", "-v", "en-us", "--", word],
        capture_output=True, text=True, timeout=10, check=True,
    )  # fmt: skip
    return ipa_to_arpabet(proc.stdout.strip())


def cmu_pronunciations(words: Iterable[str]) -> dict[str, list[str]]:
    """The CMU dictionary's pronunciations of those of ``words`` it has: word -> ARPAbet
    strings, the main one first (the dictionary's ``word(2)`` alternatives after it)."""
    wanted = set(words)
    path = get_model_path("en-us/cmudict-en-us.dict")
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path} is missing: pip install --force-reinstall pocketsphinx")
    found: dict[str, list[str]] = {}
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            head, _, phones = line.partition(" ")
            word = head.split("(")[0]
            if word in wanted:
                found.setdefault(word, []).append(phones.strip())
    return found


def out_of_vocabulary(words: Iterable[str], binary: str | None = None) -> dict[str, str]:
    """Pronunciations from espeak-ng's rules for those of ``words`` the CMU dictionary lacks.

    Returns
    -------
    dict
        word -> ARPAbet string, only for the words missing from the dictionary.
    """
    words = set(words)
    missing = words - cmu_pronunciations(words).keys()
    oov = {}
    for word in sorted(missing):
        oov[word] = espeak_pronunciation(word, binary)
        log.info("OOV word %r: pronounced %s (espeak-ng rules)", word, oov[word])
    return oov
