"""A JSGF grammar that accepts exactly a set of sentences, written compactly.

The sentences are put into a trie, the trie is minimised into a directed acyclic word graph
(equal suffixes merged, Daciuk et al. 2000), and every state reached from more than one place
becomes a named rule, so the grammar grows with the number of distinct phrasings rather than with
the number of sentences.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence


class _Node:
    __slots__ = ("children", "final")

    def __init__(self) -> None:
        self.children: dict[str, _Node] = {}
        self.final = False


def _minimise(root: _Node) -> _Node:
    """Merge states with equal right languages (bottom-up signature hashing)."""
    registry: dict[tuple, _Node] = {}

    def visit(node: _Node) -> _Node:
        for word, child in list(node.children.items()):
            node.children[word] = visit(child)
        key = (node.final, tuple(sorted((w, id(c)) for w, c in node.children.items())))
        return registry.setdefault(key, node)

    return visit(root)


def sentences_to_jsgf(sentences: Iterable[Sequence[str]], name: str = "domain") -> str:
    """A JSGF grammar whose public rule ``<command>`` accepts exactly ``sentences``.

    Parameters
    ----------
    sentences : iterable of sequence of str
        Tokenised sentences (lower-case words).
    name : str
        Grammar name.

    Returns
    -------
    str
        The grammar text.
    """
    root = _Node()
    n = 0
    for words in sentences:
        if not words:
            continue
        node = root
        for w in words:
            if not w.replace("'", "").isalpha():
                raise ValueError(f"JSGF words must be letters, got {w!r} in {' '.join(words)!r}")
            node = node.children.setdefault(w, _Node())
        node.final = True
        n += 1
    if n == 0:
        raise ValueError("sentences_to_jsgf needs at least one non-empty sentence")
    root = _minimise(root)

    indegree: Counter[int] = Counter()
    seen: set[int] = set()
    stack = [root]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        for child in node.children.values():
            indegree[id(child)] += 1
            stack.append(child)
    names: dict[int, str] = {}
    rules: list[str] = []

    def expand(node: _Node) -> str:
        """The expansion of everything after ``node`` (empty string if nothing may follow)."""
        if not node.children:
            return ""
        branches = []
        for word, child in sorted(node.children.items()):
            rest = ref(child)
            branches.append(f"{word} {rest}".strip())
        body = branches[0] if len(branches) == 1 else "( " + " | ".join(branches) + " )"
        return f"[ {body} ]" if node.final else body

    def ref(node: _Node) -> str:
        if not node.children:
            return ""
        if indegree[id(node)] < 2:
            return expand(node)
        if id(node) not in names:
            names[id(node)] = f"<s{len(names)}>"
            rules.append(f"{names[id(node)]} = {expand(node)};")
        return names[id(node)]

    top = expand(root)
    return "\n".join(["#JSGF V1.0;", f"grammar {name};", f"public <command> = {top};", *rules, ""])
