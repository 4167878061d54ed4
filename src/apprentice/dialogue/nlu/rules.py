"""The rule matcher: finds the grammar rule that best explains a delexicalised utterance."""

from __future__ import annotations

from dataclasses import dataclass

from apprentice.dialogue.nlu.grammar import RULES, Rule

__all__ = ["Match", "RuleMatcher"]


@dataclass(frozen=True)
class Match:
    """A rule that matched, with its score.

    Attributes
    ----------
    rule : Rule
    template : str
        The template that matched.
    covered : int
        Number of tokens the match spans.
    start : int
        Index of the first token it spans.
    """

    rule: Rule
    template: str
    covered: int
    start: int = 0

    @property
    def tokens(self) -> range:
        """The indices of the tokens it spans."""
        return range(self.start, self.start + self.covered)

    @property
    def key(self) -> tuple[bool, int, int]:
        """Sort key: safety first, then coverage, then priority (see the grammar's docstring)."""
        return self.rule.priority >= 3, self.covered, self.rule.priority


class RuleMatcher:
    """Scores every rule of a grammar against an utterance.

    Parameters
    ----------
    rules : sequence of Rule
        The grammar; on equal score the earlier rule wins.
    """

    def __init__(self, rules: tuple[Rule, ...] = RULES):
        names = [r.name for r in rules]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"rule names must be unique, repeated: {duplicates}")
        self.rules = rules
        self._order = {r.name: k for k, r in enumerate(rules)}  # on equal score, the earlier
        self._compiled = [(r, t.source, t.regex) for r in rules for t in r.parsed]

    def spans(self, delexicalised: list[str]) -> list[Match]:
        """Every stretch a template matches (each template's non-overlapping matches, left to
        right), in the order of the rules: "that is too fast, slow it down" holds two of the
        rule ``decrease``."""
        text = " ".join(delexicalised) + " " if delexicalised else ""
        found = []
        for rule, source, regex in self._compiled:
            if rule.anchored:
                m = regex.fullmatch(text)
                spans = [m] if m else []
            else:
                spans = list(regex.finditer(text))
            for m in spans:
                if covered := m.group().count(" "):
                    found.append(Match(rule, source, covered, text[: m.start()].count(" ")))
        return found

    def matches(self, delexicalised: list[str]) -> list[Match]:
        """Every rule that matches, by its longest stretch, best first."""
        return self.ranked(self.spans(delexicalised))

    def ranked(self, spans: list[Match]) -> list[Match]:
        """Each rule's longest stretch among ``spans`` (from :meth:`spans`), best first."""
        best: dict[str, Match] = {}
        for m in spans:
            if m.rule.name not in best or m.covered > best[m.rule.name].covered:
                best[m.rule.name] = m
        order = self._order
        return sorted(best.values(), key=lambda m: (*(-k for k in m.key), order[m.rule.name]))

    def best(self, delexicalised: list[str]) -> Match | None:
        """The best match, or None."""
        found = self.matches(delexicalised)
        return found[0] if found else None
