"""The speech tests' real synthesiser, for the ``say`` and ``listen`` commands' tests."""

from tests.speech.conftest import synth

__all__ = ["synth"]
