"""Apprentice: teach an industrial robot arm by talking to it and guiding it by hand.

The system around the :mod:`dmpplus` movement library: a message bus, a knowledge base, a dialogue
system, speech, and a simulated KUKA LBR iiwa driven by a Learn-Adapt-Produce controller.
"""

#: the one place the version is written (pyproject.toml reads it; CHANGELOG.md says what changed)
__version__ = "0.2.0"
