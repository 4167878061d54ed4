"""Shared fixtures of the speech tests: the real synthesiser and recogniser, loaded once."""

from __future__ import annotations

import pytest

from apprentice.speech.asr import Recogniser
from apprentice.speech.domain import DomainModels
from apprentice.speech.tts import Synthesiser, Voice
from apprentice.speech.voices import TEST_VOICES


@pytest.fixture(scope="session")
def synth() -> Synthesiser:
    """espeak-ng with a voice never used to train the corrector."""
    return Synthesiser(Voice(TEST_VOICES[0], speed=160))


@pytest.fixture(scope="session")
def models() -> DomainModels:
    return DomainModels.default()


@pytest.fixture(scope="session")
def recogniser(models) -> Recogniser:
    return Recogniser(models, search="grammar")
