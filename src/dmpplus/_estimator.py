"""What every model shares with a scikit-learn estimator: its parameters and its fitted state."""

from __future__ import annotations

import inspect
from typing import Any

from .exceptions import NotFittedError


class Estimator:
    """Constructor arguments stored as given; fitted attributes, ending in ``_``, set by fit.

    Reading a fitted attribute before ``fit`` raises :class:`NotFittedError` (an
    ``AttributeError`` too, so ``hasattr`` is ``False``).
    """

    def __getattr__(self, name: str) -> Any:
        # only reached when normal lookup fails: a fitted attribute read before fit
        if name.endswith("_") and not name.startswith("__"):
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet: {name} is set by fit(t, y)"
            )
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def get_params(self) -> dict[str, Any]:
        """Constructor arguments, as given."""
        names = inspect.signature(type(self).__init__).parameters
        return {k: getattr(self, k) for k in names if k != "self"}

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({params})"
