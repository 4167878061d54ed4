"""Choosing Whisper's agreement rule: decoded records -> cases -> a sweep of the thresholds.

The pipeline reads every record's n-best list once (:meth:`~apprentice.speech.pipeline.
SpeechPipeline.readings`); each setting of :data:`SWEEP` then only re-runs the arithmetic of
:func:`apprentice.speech.agreement.figures`, so a few hundred settings take seconds. Used on
development data only: the training voices cross-validated by voice (``python -m
apprentice.speech.train --whisper``) and the development family's records (``apprentice
speech-bench --records FILE --sweep``).
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence

from apprentice.speech.agreement import AgreementRule, Case, agree, figures, frame_key

#: The synthesiser families the rule may be tuned on (session 8: Flite became a development
#: family when Piper was held apart). Any other family's records are never swept.
DEVELOPMENT_FAMILIES = ("espeak-ng", "flite")
#: The settings tried: agreement, log-probability per word, coverage, corrected weight,
#: phonetic change.
SWEEP = tuple(
    AgreementRule(a, w, c, lam, ch)
    for a, w, c, lam, ch in itertools.product(
        (0.5, 0.6, 0.7, 0.8, 0.9),
        (-9.0, -1.5, -1.0, -0.7),
        (0.0, 0.3, 0.5, 0.6, 0.7),
        (0.0, 0.5, 1.0),
        (0.3, 0.5),
    )
)


def loose_sweep(base: AgreementRule) -> tuple[AgreementRule, ...]:
    """The settings of the loose readings tried around ``base`` (session 8): least agreement,
    content coverage (None: no loose readings), the moving commands' agreement and the least
    span; ``base``'s other thresholds kept."""
    return tuple(
        dataclasses.replace(
            base,
            min_agreement=a,
            min_content_coverage=c,
            loose_moving_agreement=m,
            min_loose_span=n,
        )
        for a, c, m, n in itertools.product(
            (0.5, 0.6, 0.7, 0.8), (None, 0.6, 0.7, 0.8, 1.0), (0.7, 0.8, 0.9, 1.01), (1, 2, 3)
        )
        if c is not None or (m, n) == (0.9, 2)  # without loose readings those two do nothing
    )


#: How many refusals one confident wrong command is counted as when a rule is chosen
#: (:func:`choose`): a robot that asks again loses a turn; one that acts on a misheard
#: command does the wrong thing, and the operator must notice and undo it.
WRONG_COMMAND_COST = 5.0


def utility(right: float, wrong: float, cost: float = WRONG_COMMAND_COST) -> float:
    """Intent+slot accuracy minus ``cost`` times the confident wrong commands (both in %)."""
    return right - cost * wrong


def choose(sweeps: Sequence[Sequence[tuple]], cost: float = WRONG_COMMAND_COST,
           ceiling: Sequence[float] | None = None) -> int:  # fmt: skip
    """Index of the rule with the most :func:`utility` summed over several sweeps of the same
    rules (one per development set); on a tie the first. With ``ceiling`` (a confident-wrong
    rate per sweep, in %), only rules at or under it on every set are chosen from (none:
    ValueError)."""
    n = len(sweeps[0])
    if any(len(rows) != n for rows in sweeps):
        raise ValueError("every sweep must try the same rules")
    allowed = [
        i
        for i in range(n)
        if ceiling is None
        or all(rows[i][3] <= top + 1e-9 for rows, top in zip(sweeps, ceiling, strict=True))
    ]
    if not allowed:
        raise ValueError("no rule stays under the ceiling of confident wrong commands")
    return max(allowed, key=lambda i: sum(utility(rows[i][1], rows[i][3], cost)
                                          for rows in sweeps))  # fmt: skip


def gold_key(record: dict, nlu) -> tuple:
    """The frame that was said (:func:`apprentice.speech.crossbench.said_frame`) as a key."""
    from apprentice.speech.crossbench import said_frame

    said = said_frame(record, nlu)
    return frame_key(said["intent"], said["slots"])


def cases_of(records: Sequence[dict], pipeline, search: str = "whisper") -> list[Case]:
    """One :class:`~apprentice.speech.agreement.Case` per record, read by ``pipeline``."""
    from apprentice.speech.pipeline import STOP_WINDOW, _frame_key

    nlu = pipeline._part("nlu")
    pipeline._part("snapper")  # loads the models the stop check reads
    out = []
    for rec in records:
        nbest = rec["searches"][search]["nbest"]
        texts, scores = [t for t, _ in nbest], [s for _, s in nbest]
        stop = pipeline._stop_order(texts[:STOP_WINDOW]) if pipeline.safe_stop else None
        out.append(Case(
            tuple(pipeline.readings(texts, scores)) if texts else (), gold_key(rec, nlu),
            stop is not None, _frame_key(nlu.parse(stop)) if stop else None,
        ))  # fmt: skip
    return out


def sweep(cases: Sequence[Case], rules: Sequence[AgreementRule] = SWEEP) -> list[tuple]:
    """``(rule, intent+slot %, refused %, confident wrong %)`` for every rule."""
    return [(rule, *figures(cases, rule)) for rule in rules]


def frontier(rows: Sequence[tuple]) -> list[tuple]:
    """The rows no other row beats on both intent+slot and confident wrong, fewest confident
    wrong first."""
    out, best = [], -1.0
    for row in sorted(rows, key=lambda r: (r[3], -r[1])):
        if row[1] > best:
            out.append(row)
            best = row[1]
    return out


def print_sweep(rows: Sequence[tuple], title: str, file=None) -> None:
    """The frontier of a sweep, one setting a line."""
    print(f"\n{title}: the settings no other beats on both counts", file=file)
    print("agreement  logprob/word  coverage  corrected  change  content  moving  span  "
          "int+slot %  refused %  confident wrong %", file=file)  # fmt: skip
    for rule, right, refused, wrong in frontier(rows):
        content = "-" if rule.min_content_coverage is None else f"{rule.min_content_coverage:.2f}"
        print(f"{rule.min_agreement:9.2f}  {rule.min_word_logprob:12.2f}  "
              f"{rule.min_coverage:8.2f}  {rule.corrected_weight:9.2f}  {rule.max_change:6.2f}  "
              f"{content:>7s}  {rule.loose_moving_agreement:6.2f}  {rule.min_loose_span:4d}  "
              f"{right:10.1f}  {refused:9.1f}  {wrong:17.2f}", file=file)  # fmt: skip


#: Why an utterance was refused (:func:`refusal_reason`), in the order they are checked.
REFUSAL_REASONS = ("nothing heard", "no rule", "unknown word", "coverage", "agreement", "log-prob")


def refusal_reason(case: Case, rule: AgreementRule) -> str | None:
    """Why ``rule`` refuses ``case`` (one of :data:`REFUSAL_REASONS`), None if it acts. When no
    hypothesis is complete, the reason is that of the most probable one as heard: the NLU's
    rules do not read it, it has a word outside the domain, or its rule covers too little."""
    if case.stop:
        return None
    verdict = agree(case.readings, rule)
    if verdict.act:
        return None
    if verdict.parse is None:
        if not case.readings:
            return "nothing heard"
        heard = max(case.readings, key=lambda r: r.posterior).heard
        if not heard.rules:
            return "no rule"
        return "unknown word" if not heard.known else "coverage"
    low = verdict.agreement >= rule.min_agreement and verdict.word_logprob < rule.min_word_logprob
    return "log-prob" if low else "agreement"  # (or under the moving commands' threshold)
