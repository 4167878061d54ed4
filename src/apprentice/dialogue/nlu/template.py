"""A tiny JSGF-like template language for the NLU grammar.

A template is a sequence of words, alternatives ``(a | b c)``, optionals ``[the]`` and slot
references ``{part}`` (``{value}`` stands for any task-parameter slot). The same parsed template
serves three purposes:

* matching: it compiles to a regular expression over delexicalised text (slot values
  replaced by ``<slot>`` tokens, every token followed by one space);
* generation: :meth:`Template.sample` draws one expansion at random, the slot references left
  as placeholders for the corpus generator to fill;
* export: :meth:`Template.jsgf` writes the JSGF right-hand side for the speech recogniser.

Examples
--------
>>> t = Template.parse("[please] (glue | apply glue to) the {part}")
>>> bool(t.regex.search("please glue the <part> "))
True
"""

from __future__ import annotations

import random
import re
from dataclasses import dataclass
from functools import cached_property

from apprentice.dialogue.nlu.entities import VALUE_SLOTS

_TOKEN = re.compile(r"\s*(\(|\)|\[|\]|\||\{[a-z_]+\}|[^\s()\[\]|{}]+)")


@dataclass(frozen=True)
class Word:
    """A literal word."""

    text: str


@dataclass(frozen=True)
class Slot:
    """A slot reference ``{name}``."""

    name: str


@dataclass(frozen=True)
class Seq:
    """A sequence of items."""

    items: tuple


@dataclass(frozen=True)
class Alt:
    """Alternatives; exactly one is taken."""

    options: tuple


@dataclass(frozen=True)
class Opt:
    """An optional item."""

    item: object


def _parse(tokens: list[str], pos: int, closer: str | None, source: str):
    """Recursive-descent parser; returns (node, next position)."""
    options: list[Seq] = []
    items: list = []
    while pos < len(tokens):
        tok = tokens[pos]
        if tok in (")", "]"):
            if tok != closer:
                raise ValueError(f"template {source!r}: unexpected {tok!r}")
            break
        pos += 1
        if tok == "|":
            options.append(Seq(tuple(items)))
            items = []
        elif tok == "(":
            node, pos = _parse(tokens, pos, ")", source)
            items.append(node)
            pos += 1
        elif tok == "[":
            node, pos = _parse(tokens, pos, "]", source)
            items.append(Opt(node))
            pos += 1
        elif tok.startswith("{"):
            items.append(Slot(tok[1:-1]))
        else:
            items.append(Word(tok))
    else:
        if closer is not None:
            raise ValueError(f"template {source!r}: missing {closer!r}")
    options.append(Seq(tuple(items)))
    if any(not o.items for o in options):
        raise ValueError(f"template {source!r}: empty alternative")
    node = options[0] if len(options) == 1 else Alt(tuple(options))
    return node, pos


def _regex(node) -> str:
    if isinstance(node, Word):
        return re.escape(node.text) + " "
    if isinstance(node, Slot):
        if node.name == "value":  # any task-parameter slot
            return "<(?:" + "|".join(VALUE_SLOTS) + ")> "
        return f"<{node.name}> "
    if isinstance(node, Seq):
        return "".join(_regex(i) for i in node.items)
    if isinstance(node, Alt):
        # the longest alternative first: a regular expression takes the first one that fits, and
        # "(go | go for it)" would match "go" of "go for it" and leave "for it" unexplained
        options = sorted(node.options, key=_longest, reverse=True)
        return "(?:" + "|".join(_regex(o) for o in options) + ")"
    return "(?:" + _regex(node.item) + ")?"


def _longest(node) -> int:
    """The most tokens an expansion of ``node`` has."""
    if isinstance(node, Word | Slot):
        return 1
    if isinstance(node, Seq):
        return sum(_longest(i) for i in node.items)
    if isinstance(node, Alt):
        return max(_longest(o) for o in node.options)
    return _longest(node.item)


def _sample(node, rng: random.Random, p_optional: float) -> list[str]:
    if isinstance(node, Word):
        return [node.text]
    if isinstance(node, Slot):
        return ["{" + node.name + "}"]
    if isinstance(node, Seq):
        return [w for i in node.items for w in _sample(i, rng, p_optional)]
    if isinstance(node, Alt):
        return _sample(rng.choice(node.options), rng, p_optional)
    return _sample(node.item, rng, p_optional) if rng.random() < p_optional else []


def _count(node) -> int:
    if isinstance(node, Word | Slot):
        return 1
    if isinstance(node, Seq):
        n = 1
        for i in node.items:
            n *= _count(i)
        return n
    if isinstance(node, Alt):
        return sum(_count(o) for o in node.options)
    return 1 + _count(node.item)


def _jsgf(node) -> str:
    if isinstance(node, Word):
        # a typed symbol such as "=" is not spoken (apprentice.speech.text drops it too)
        return node.text if node.text.replace("'", "").isalnum() else "<NULL>"
    if isinstance(node, Slot):
        return f"<{node.name}>"
    if isinstance(node, Seq):
        return " ".join(_jsgf(i) for i in node.items)
    if isinstance(node, Alt):
        return "( " + " | ".join(_jsgf(o) for o in node.options) + " )"
    return "[ " + _jsgf(node.item) + " ]"


def _words(node) -> set[str]:
    if isinstance(node, Word):
        return {node.text}
    if isinstance(node, Slot):
        return set()
    if isinstance(node, Seq):
        return set().union(*(_words(i) for i in node.items)) if node.items else set()
    if isinstance(node, Alt):
        return set().union(*(_words(o) for o in node.options))
    return _words(node.item)


def _slots(node) -> set[str]:
    if isinstance(node, Slot):
        return {node.name}
    if isinstance(node, Seq):
        return set().union(*(_slots(i) for i in node.items)) if node.items else set()
    if isinstance(node, Alt):
        return set().union(*(_slots(o) for o in node.options))
    if isinstance(node, Opt):
        return _slots(node.item)
    return set()


@dataclass(frozen=True)
class Template:
    """A parsed template.

    Parameters
    ----------
    source : str
        The template text, e.g. ``"(start | begin) [the] teaching [mode]"``.
    root : Seq or Alt
        Its syntax tree.
    """

    source: str
    root: object

    @classmethod
    def parse(cls, source: str) -> Template:
        """Parse ``source``; raises ValueError naming the template if it is malformed."""
        if not isinstance(source, str) or not source.strip():
            raise ValueError(f"template must be a non-empty string, got {source!r}")
        tokens = _TOKEN.findall(source)
        if "".join(tokens) != re.sub(r"\s+", "", source):
            raise ValueError(f"template {source!r}: unknown characters")
        root, pos = _parse(tokens, 0, None, source)
        if pos != len(tokens):
            raise ValueError(f"template {source!r}: unbalanced {tokens[pos]!r}")
        return cls(source, root)

    @cached_property
    def regex(self) -> re.Pattern:
        """Regex over delexicalised text; matches start at a token boundary."""
        return re.compile("(?:^|(?<= ))" + _regex(self.root))

    def sample(self, rng: random.Random, p_optional: float = 0.5) -> list[str]:
        """One random expansion as a list of words and ``{slot}`` placeholders."""
        return _sample(self.root, rng, p_optional)

    @property
    def n_expansions(self) -> int:
        """How many distinct word sequences the template expands to (slots counted once)."""
        return _count(self.root)

    @property
    def words(self) -> set[str]:
        """Every literal word of the template."""
        return _words(self.root)

    @property
    def slots(self) -> set[str]:
        """Names of the slots the template refers to."""
        return _slots(self.root)

    def jsgf(self) -> str:
        """The template as a JSGF rule expansion (slots as ``<slot>`` rule references)."""
        return _jsgf(self.root)
