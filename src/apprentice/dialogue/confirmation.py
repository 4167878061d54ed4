"""The one gate between the dialogue and a motion: a proposal that states every value, and its yes.

The dialogue manager never starts a motion on a command alone. Whatever the operator asked for
("glue the whole rabbit", "again", "continue from where you stopped"), the manager first makes a
:class:`Proposal`: it says a question that names the figurine, the part, the glue type and the
speed (and the spacing in point mode, and where on the path it would begin), and remembers the
exact :class:`~apprentice.messages.TaskParameters` it stated. The motion starts only when the
next utterance answers that question -- :meth:`Proposal.accepts` -- and the values are still the
ones stated; the proposal is then used up, so a second "yes" cannot start a second motion.

Any other path that wants to move the arm (a low-confidence recognition that is not trusted, a
GUI button) goes through the same :class:`Proposal`: the manager's ``confirm`` state is the only
state from which the transition table lets a motion begin.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from apprentice.messages import TaskParameters

__all__ = ["AFFIRMATIONS", "Proposal", "ProposalKind"]

ProposalKind = Literal["execute", "resume", "restart", "resume_or_restart", "teach"]

#: intents that answer a proposal with yes ("yes", "go ahead", "glue it")
AFFIRMATIONS = frozenset({"affirm", "execute"})

#: the answers that choose one side of an either-or ("resume_or_restart") question
_EITHER_OR: dict[str, ProposalKind] = {"resume": "resume", "restart": "restart"}


@dataclass(frozen=True)
class Proposal:
    """A question the robot asked before a motion.

    Attributes
    ----------
    kind : {"execute", "resume", "restart", "resume_or_restart", "teach"}
        What a yes starts: the whole path, the rest of a stopped one (from ``start_phase``),
        the whole path again, or -- for ``"resume_or_restart"``, an either-or question -- the
        one the answer names; ``"teach"`` starts teaching mode.
    params : TaskParameters
        The values the question stated.
    question : str
        The question, as said.
    start_phase : float
        Phase of the path a resumed execution begins at.
    """

    kind: ProposalKind
    params: TaskParameters
    question: str
    start_phase: float = 0.0

    def accepts(self, intent: str, params: TaskParameters) -> ProposalKind | None:
        """What the answer ``intent`` starts with the values now set, or None.

        None when the values are not those stated, when the answer is not an affirmation, or
        when an either-or question is answered with a plain yes (it does not say which).
        """
        if params != self.params:
            return None
        if self.kind == "resume_or_restart":
            return _EITHER_OR.get(intent)
        if intent in AFFIRMATIONS or (intent == self.kind and intent in ("resume", "restart")):
            return self.kind
        return None
