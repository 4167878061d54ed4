"""The exceptions dmpplus raises besides ``ValueError`` and ``TypeError``."""

from __future__ import annotations

__all__ = ["NotFittedError"]


class NotFittedError(ValueError, AttributeError):
    """A fitted attribute (one ending in ``_``) read, or a model used, before ``fit``.

    Both a :class:`ValueError` and an :class:`AttributeError`, as scikit-learn's is, so that
    ``hasattr(model, "weights_")`` is ``False`` on an unfitted model and ``except ValueError``
    still catches it.
    """
