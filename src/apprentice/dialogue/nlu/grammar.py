"""The NLU grammar as data: intents, and the rules that recognise them.

Each :class:`Rule` names an intent and lists templates in the language of
:mod:`apprentice.dialogue.nlu.template`. Templates are written over *normalised, delexicalised*
text: lower case, contractions expanded (``do not``, ``i am``, ``let us``), no filler words, and
slot values already replaced by slot references (``{part}``, ``{speed_mm_s}``, ...; ``{value}``
stands for any task-parameter slot). The matcher (:mod:`apprentice.dialogue.nlu.rules`) compiles
them; the corpus (:mod:`apprentice.dialogue.corpus`) expands them into training sentences and the
speech recogniser's grammar.

Scoring: safety rules (``priority`` 3: the stop order, and what must override it, such as "stop
teaching") come first whatever else matched; then the number of tokens the match covers, so that
"stop teaching" (two tokens) beats "stop" (one) and "yes, glue the head" is a command, not a bare
yes; then the priority (2 = commands, 1 = parameter settings, 0 = social replies), so that "glue
the head in point mode" is a command that carries settings. ``anchored`` rules must cover the
whole utterance.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from apprentice.dialogue.nlu.template import Template

__all__ = ["INTENTS", "NEGATED", "REQUEST_FRAME", "RULES", "Rule"]

#: intent -> what the operator means by it (documentation and NLG)
INTENTS: dict[str, str] = {
    "greet": "a greeting",
    "thanks": "thanks",
    "affirm": "yes / confirm what the robot proposed",
    "deny": "no / reject what the robot proposed",
    "correct": 'a correction of a value just given ("no, point gluing")',
    "set_parameters": "set one or several task parameters (speed, glue type, part, spacing)",
    "execute": "execute the configured gluing task (optionally with parameters)",
    "restart": "start an execution that was stopped again from the beginning",
    "resume": "continue an execution that was stopped from where it stopped",
    "derive_task": "create a figurine's task from another's ('the rabbit is the bear with another"
    " head')",
    "repeat": "do the last task again",
    "reconfigure": "change the configuration of the task before running it",
    "teach_start": "start teaching mode (kinaesthetic demonstration)",
    "teach_stop": "end teaching mode (the demonstration is complete)",
    "adapt": "re-teach one part of a learned task",
    "stop": "stop the robot now (from anywhere)",
    "switch_task": "switch to another task or figurine",
    "ask_recommendation": "ask the knowledge base for a recommended value",
    "accept_recommendation": "take the value just recommended",
    "load_model": "load a learned model from the knowledge base",
    "list_tasks": "ask which tasks the robot has learned",
    "status": "ask what the robot is doing or how it is configured",
    "help": "ask what can be said",
    "say_again": "ask the robot to repeat its last sentence",
    "finish": "end the session",
}


@dataclass(frozen=True)
class Rule:
    """One grammar rule.

    Parameters
    ----------
    name : str
        Unique rule name (reported in the frame).
    intent : str
        Key of :data:`INTENTS`.
    templates : tuple of str
        Alternative templates; a rule matches if any template does.
    priority : int
        Score class: 3 safety, 2 command, 1 setting, 0 social.
    anchored : bool
        Whether a template must cover the whole utterance.
    slots : dict
        Constant slots the rule adds (``{"speed_change": "faster"}``).
    """

    name: str
    intent: str
    templates: tuple[str, ...]
    priority: int = 2
    anchored: bool = False
    slots: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.intent not in INTENTS:
            raise ValueError(f"rule {self.name!r}: unknown intent {self.intent!r}")
        if not self.templates:
            raise ValueError(f"rule {self.name!r}: no templates")

    @cached_property
    def parsed(self) -> tuple[Template, ...]:
        """The parsed templates."""
        return tuple(Template.parse(t) for t in self.templates)


_ROBOT_NOUN = "(robot | arm | machine | movement | motion | execution | gluing | everything | it)"
_TEACH_NOUN = "(teaching | teach | learning | demonstration | training | recording)"
_TASK_NOUN = "(task | job | program | process | gluing | execution | work)"
_MODEL_ADJ = "(learned | learnt | saved | stored | trained | previous | old | existing | known)"
_MODEL_NOUN = "(model | task | skill | path | program | movement | trajectory)"
_FIG_NOUN = "(task | figurine | figure | workpiece | piece)"
_WHO = "(i | we)"
#: what a correction may add after the value: the value it replaces ("dots, not a line")
_NOT_THAT = "[but] not [a | the] ({value} | {number})"
_GO_ON = "(continue | resume | carry on | go on | keep going)"
_FROM_START = "from (the [very] (beginning | start | top) | scratch)"
#: the part a derived task changes ("but with a different head", "only the body is different")
_OTHER_PART = (
    "([but | only | except] [with] (another | a different | a new | an other | its own) {part}"
    " | [but | only | except] [the] {part} (is | being) different | [only] [the] {part} differs"
    " | [but | and | only] change [the] {part})"
)
#: What an operator may put before an order ("let us start teaching"): a rule whose order can
#: follow it takes it too, or "let us start" of ``execute_go`` spans more and wins.
_LEAD_IN = "[you can | you may | we can | let us | let me | i want to | i would like to]"

#: The frames an operator wraps any order or setting in: a request ("could you", "would you
#: mind", "is it possible to"), a wish ("i would like you to", "we need to"), a suggestion ("i
#: think we should", "let us try to", "how about"). A match of a rule of priority 1 or more
#: takes the frames right before it (:meth:`apprentice.dialogue.nlu.rules.RuleMatcher.spans`),
#: so that "could you reconfigure the task" is read whole and "i want to teach the head again"
#: is the re-teaching of ``adapt`` (six tokens), not the teaching of "i want to teach" (four).
REQUEST_FRAME = Template.parse(
    "[i think | i guess | i reckon | i suppose | i believe | so | and | maybe]"
    " ((would | will | do) you mind"
    " | (can | could | would | will | may) (you | we | i) [please]"
    " | (i | we) (would like | want | need) [you | us] to"
    " | (i | we) (would like | want | need | would prefer)"
    " | (is | would) [it] [be] (possible | ok | okay) [for (you | us | me)] to"
    " | do you think (you | we) (can | could)"
    " | ((would | will) you be | are you) able to"
    " | (can | could | would) you tell me | let me know"
    " | (i | we) (was | were | am) wondering if (you | we) (can | could)"
    " | (i | we) would appreciate it if (you | we) (can | could | would)"
    " | any chance (you | we) (can | could) | would you be so kind as to"
    " | (you | we) (might | may) want to | it (might | would) be (better | best) to"
    " | it is time to | shall (we | i) | (i | we) (want | would like) that you"
    " | (we | you) (should | could | can | might | must | need to | have to | ought to)"
    " | [let us] try [to] | (how | what) about)"
)

RULES: tuple[Rule, ...] = (
    # ---------------------------------------------------------------- social
    Rule(
        "greet_hello",
        "greet",
        (
            "(hello | hi | hey | hiya | howdy | greetings"
            " | good (morning | afternoon | evening | day)) [again | there | everyone | all]",
        ),
        priority=0,
    ),
    Rule(
        "greet_time",
        "greet",
        ("(morning | afternoon | evening) [again | there | everyone | all]",),
        priority=0,
        anchored=True,
    ),
    Rule(
        "greet_how",
        "greet",
        (
            "how are you [doing] [today]",
            "(nice | good | glad) to (meet | see) you",
            "how is it going",
        ),
        priority=0,
    ),
    Rule(
        "thanks",
        "thanks",
        (
            "(thank you | thanks | cheers | ta | much appreciated) [very much | a lot | so much]"
            " [(that | it) (was | is | looks | looked) [really | very] (great | good | nice"
            " | perfect | lovely | fine | brilliant | grand)]",
            "(good | nice | great | lovely | brilliant | excellent) (job | work)",
            "(that is | that was | that looks) (brilliant | lovely | grand | excellent | wonderful"
            " | superb) [thanks | thank you | cheers | ta]",
            "well done",
        ),
        priority=0,
    ),
    Rule(
        "affirm_word",
        "affirm",
        (
            "(yes | yeah | yep | yup | sure | okay | ok | alright | all right | correct"
            " | right | exactly | affirmative | indeed | of course | certainly | absolutely | fine"
            " | perfect | great | good | agreed | definitely | aye)",
        ),
        priority=0,
    ),
    Rule(
        "affirm_phrase",
        "affirm",
        (
            "that is (right | correct | fine | good | it | ok | okay | perfect | the one"
            " | what i (want | wanted | meant | said | asked for))",
            "(sounds | looks) (good | fine | right | great)",
            "go ahead",
            "(do it | do that)",
            "[yes] (i | we) confirm",
            "confirmed",
            "that works",
            "why not",
            "(i | we) agree",
            "(yes | okay) (go | do it)",
        ),
        priority=0,
    ),
    Rule(
        # what is left of "please do" and "not really" once the normaliser drops "please" and
        # "really" (a lone "do" or "not" in a longer sentence is no answer)
        "answer_bare",
        "affirm",
        ("[yes | okay | sure] do [so]",),
        priority=0,
        anchored=True,
    ),
    Rule("deny_bare", "deny", ("not",), priority=0, anchored=True),
    Rule(
        "deny_word",
        "deny",
        (
            "(no | nope | nah | negative | wrong | incorrect | never mind | no way"
            " | not at all | not yet | (definitely | certainly | absolutely | of course) not)",
        ),
        priority=0,
    ),
    Rule(
        "deny_phrase",
        "deny",
        (
            "(that is | it is) (wrong | not right | incorrect | not correct | not it"
            " | not what i want)",
            "do not (do that | do it | bother)",
            "cancel [that | it | this]",
            "(i | we) do not (want | think so | agree)",
            "(i | we) (changed | change) my mind",
            "not like that",
            "leave it [as it is | like that | alone]",
            "(no | not) (thanks | thank you)",
        ),
        priority=0,
    ),
    # ---------------------------------------------------------------- corrections
    Rule(
        "correct_no",
        "correct",
        (
            "(no | nope | wrong | not) [wait] [i (said | meant | mean | wanted)"
            " | it (should be | is)] [the] {value}",
            "no [it should be | make it | i want | use] [the] {value}",
        ),
        priority=1,
    ),
    Rule(
        "correct_meant",
        "correct",
        (
            "i (meant | said | mean | wanted | asked for) [the] {value} [" + _NOT_THAT + "]",
            "(actually | rather | instead | sorry | correction) [make it | use | the] {value}"
            " [" + _NOT_THAT + "]",
            "{value} (instead | rather) [of {value}]",
            "not ({value} | {number}) [but] [the] {value}",
            "make that {value}",
            "{value} not {value}",
        ),
        priority=1,
    ),
    # ---------------------------------------------------------------- parameters
    Rule(
        "set_to",
        "set_parameters",
        (
            "(set | change | make | put | adjust | switch | fix | update) [the] {parameter}"
            " [to | at | as | on] [the] {value}",
            "[the] {parameter} [is | should be | must be | to be | to | =] [the] {value}",
            "[the] (glue | gluing) (is | should be | must be | to be) [a | the] {glue_type}",
            "[with] [a | the] {parameter} of {value}",
        ),
        priority=1,
    ),
    Rule(
        "set_use",
        "set_parameters",
        (
            "(use | using | with | apply | choose | select | prefer | go with | go for"
            " | let us go with | make it | set | let us use | let us have | (i | we) (need | want"
            " | would like | would prefer) | (can | could) (i | we) (have | get) | give me)"
            " [the | a | some] {value}",
            "(at | with) [a] {speed_mm_s}",
            "[let us] say [a | the] {value}",
            "[at] {speed_mm_s} [(should | will | would) do]",
        ),
        priority=1,
    ),
    Rule(
        "set_mode",
        "set_parameters",
        (
            "{glue_type} (mode | gluing | glue | application | dispensing | pattern | style)",
            "(in | with) [a] {glue_type} [mode]",
            "(switch | change | go) to [a | the] {glue_type} [mode]",
            "[{glue_type}] (every | each) {point_spacing_mm}",
            "[[(put | place | space | set | use) [the]] {glue_type} [spaced | placed]]"
            " {point_spacing_mm} (apart"
            " | between [the] {glue_type} | {parameter} | intervals)",
            "[glue] only [the] {part}",
            "{part} only",
            "(put | set | switch) it (in | to | on) [a] {glue_type} [mode]",
            "[the] [whole | entire] {part} (glued | done)",
            "(on | for | along) the {part}",
        ),
        priority=1,
    ),
    Rule(
        "value_answer",
        "set_parameters",
        (
            "[the | a] {value} [[and] [at] [the | a] {value} [[and] [at] [the | a] {value}]]"
            " [(would be | is | sounds | seems) (good | fine | better | great | best | right"
            " | perfect)]",
            "{number}",
        ),
        priority=1,
        anchored=True,
    ),
    Rule(
        "increase",
        "set_parameters",
        (
            "[go | move | have it | make it] [a] [bit | little | touch] faster",
            "make [the] {parameter} (faster | higher | bigger)",
            "[the] {parameter} (needs to be | should be | must be | has to be) (higher | bigger"
            " | larger | faster)",
            "{parameter} [it] up",
            "(increase | raise) the {parameter}",
            "(bump | turn | crank | push | bring) [the] {parameter} up",
            "(bump | turn | crank | push) up [the] {parameter}",
            "(more | higher | bigger | larger) {parameter}",
            "[(you are | it is) (going | moving)] (too | very) (slow | sluggish)",
        ),
        priority=1,
        slots={"adjust": "increase"},
    ),
    Rule(
        "decrease",
        "set_parameters",
        (
            "[go | move | have it | make it] [a] [bit | little | touch] (slower | more slowly"
            " | more slow)",
            "make [the] {parameter} (slower | more slow | lower | smaller)",
            "[the] {parameter} (needs to be | should be | must be | has to be) (lower | smaller"
            " | slower)",
            "slow [it] down [a (bit | little | touch)]",
            "(decrease | reduce | lower) the {parameter}",
            "(turn | bring | take | knock) [the] {parameter} down",
            "(turn | bring | take) down [the] {parameter}",
            "(less | lower | smaller) {parameter}",
            "[(you are | it is) (going | moving)] (too | very) (fast | quick | rapid)",
        ),
        priority=1,
        slots={"adjust": "decrease"},
    ),
    # ---------------------------------------------------------------- execution
    Rule(
        "execute_glue",
        "execute",
        (
            "(glue [along | on | around] | apply [some] glue (to | on | along)"
            " | put [some] glue (on | along) | dispense [some] glue (on | along))"
            " [the] [whole | entire] ({part} | {figurine} | it | this | that | one)",
            "do the ({part} | {figurine})",
            "have a go at [the] ({part} | {figurine})",
            "(start | begin) (to glue | gluing)",
        ),
    ),
    Rule(
        "execute_start",
        "execute",
        (
            "(start | begin | commence | launch) [the] " + _TASK_NOUN,
            "(execute | run | perform | carry out) [the | this | that | it] [" + _TASK_NOUN + "]",
        ),
    ),
    Rule(
        "execute_go",
        "execute",
        (
            "(you can | you may | let us) (start | begin | go | glue)",
            "(start | glue | begin)",
            "(go | let us go | off you go | off we go | here we go | go for it)",
            "[let us] get (going | started | gluing)",
            "time to (glue | start | get going | go)",
        ),
    ),
    Rule(
        "restart",
        "restart",
        (
            "(restart | re start | rerun) [the] [whole | entire] [" + _TASK_NOUN + "]",
            _LEAD_IN
            + " (start | begin) [it | the "
            + _TASK_NOUN
            + "] (again | [all] over [again] | "
            + _FROM_START
            + ")",
            _LEAD_IN + " (try | start | begin) [it] again",
            "[go | glue it | do it | run it] [again] " + _FROM_START,
        ),
    ),
    Rule(
        "resume",
        "resume",
        (
            "(resume | continue) [with] [the] [" + _TASK_NOUN + "]",
            "(carry on | keep going | go on) [from there]",
            "(" + _GO_ON[1:-1] + " | start | pick up) [from] where (you | we | it)"
            " (stopped | left off | were | was)",
            "(finish | do | glue) the rest [of it | of the " + _TASK_NOUN + "]",
        ),
    ),
    Rule(
        "derive_like",
        "derive_task",
        (
            "[the] {figurine} [is] [just] [like | the same as] [the] {figurine} " + _OTHER_PART,
            "[the] {figurine} is [just] (like | the same as) [the] {figurine}",
            "(do | make | glue) [the] {figurine} (like | the same as) [the] {figurine}"
            " [" + _OTHER_PART + "]",
        ),
        slots={"derive_order": "target_first"},
    ),
    Rule(
        "derive_from",
        "derive_task",
        (
            "(make | build | start | derive) [the] {figurine} [task] from [the] {figurine} [task]"
            " [" + _OTHER_PART + "]",
        ),
        slots={"derive_order": "target_first"},
    ),
    Rule(
        "derive_copy",
        "derive_task",
        (
            "(copy | base | derive | start) [the] [task of] [the] {figurine} (to | for | on"
            " | onto | into) [the] {figurine}",
        ),
        slots={"derive_order": "source_first"},
    ),
    Rule(
        "repeat",
        "repeat",
        (
            "(repeat | redo) [it | the (task | gluing | job | last task | same | execution)]",
            "(do | glue) (it | that | the same) (again | once more | one more time)",
        ),
    ),
    Rule(
        "repeat_again",
        "repeat",
        (
            "(once more | one more (time | round))",
            "again",
            "(same | the same) (again | thing)",
            "[do] [the] same as (last time | before | the last (one | time | task))",
            "another (one | round | run | time)",
            "(do | make) another [one]",
        ),
    ),
    Rule(
        "reconfigure",
        "reconfigure",
        (
            "(reconfigure | re configure | reset | change | modify | redo | edit | adjust | tweak"
            " | alter | update) [the | a few | some] (parameters | settings | configuration | setup"
            " | config)"
            " [first | before (we start | starting | running it | we run it | we begin)]",
            "(new | different | other) (parameters | settings | configuration)",
            "[re] configure [the] [task | parameters | gluing]",
            _LEAD_IN + " reconfigure [the] [task | it]",
            "(i | we) (want | would like | need) to change (something | the settings | a parameter"
            " | the parameters)",
            "change something",
            "set (it | things) up (differently | again)",
        ),
    ),
    # ---------------------------------------------------------------- teaching
    Rule(
        "teach_mode",
        "teach_start",
        (
            _LEAD_IN
            + " (start | begin | enter | switch to | go to | activate | turn on) [the | a] [new] "
            + _TEACH_NOUN
            + " [mode] [[of | for] [the] ({part} | {figurine})]",
            _TEACH_NOUN + " mode",
        ),
    ),
    Rule(
        "teach_show",
        "teach_start",
        (
            "(teach | show) you [a | the | this] [new] [task | path | way | movement | how]",
            "(teach | show) you something [new]",
            "(let me | i will | i want to | i am going to) (show | teach) you [how] [the]"
            " {figurine} [is done | goes]",
            "(let me | i will | i want to | i am going to | i would like to) (show | teach"
            " | demonstrate) [you] [how (it is done | to do it | it goes)]",
            "(learn | record) [a | the | this] [new] (task | path | movement | demonstration"
            " | trajectory)",
            "watch (me | this | how | what i do)",
            "[i will | let me] guide [you | the [arm | machine]]",
            "new demonstration",
        ),
    ),
    Rule(
        "teach_stop",
        "teach_stop",
        (
            "(stop | end | finish | exit | leave | quit | turn off | close | done | finished)"
            " [the] " + _TEACH_NOUN + " [mode]",
            _WHO + " (am | are) (done | finished) (teaching | showing | demonstrating | with the"
            " demonstration)",
            "[the] (demonstration | recording) is (done | finished | complete | over)",
            "end of [the] (demonstration | recording)",
            _TEACH_NOUN + " [is] (done | finished | over | complete)",
            "no more " + _TEACH_NOUN,
            "that (is | was) the (demonstration | path | whole path | movement)",
            "(done | finished) (showing | demonstrating)",
        ),
        priority=3,
    ),
    Rule(
        "adapt",
        "adapt",
        (
            "(redo | reteach | re teach | relearn | re learn | correct | fix | adjust | adapt"
            " | improve"
            " | change | modify | update | repair) [the] [path | movement | trajectory] [of | for]"
            " [the] {part}",
            "(teach | show) [you] [the] {part} again",
            "[the] {part} (is | was | looks | went | came out | turned out | has come out"
            " | come out) [a bit | a little] (wrong | bad | not good | not so good | no good | off"
            " | not right | crooked | incorrect | ugly | wonky | messy | uneven) [there]",
            "(let me | i will | i want to) (redo | reteach | show you | teach you) [the] {part}",
            "[the] {part} needs (to be (taught | shown | done | redone) again | another"
            " (demonstration | try | go | attempt | pass) | fixing | redoing)",
            "(let me | i will | i want to | let us) (redo | reteach | fix | show [you] | teach"
            " [you]) (it | that) [again]",
            "(let me | i will) (show | teach) you again",
            "(partial | partly) (reteaching | re teaching | teaching | demonstration)",
            "(reteach | re teach) [a | one] {parameter}",
        ),
    ),
    # ---------------------------------------------------------------- stop (pre-empts)
    Rule(
        "stop",
        "stop",
        (
            "(stop | halt | freeze | abort | emergency | brake)",
            "stop [the] [" + _ROBOT_NOUN[1:-1] + "]",
            "(emergency | e) stop",
            "stop [right] [there]",
            "(do not | never) move [it | the (arm | machine)] [yet]",
        ),
        priority=3,
    ),
    Rule(
        "stop_wait",
        "stop",
        ("(wait | hold on | hold it | pause | careful | watch out | look out) [right] [there]",),
        anchored=True,
    ),
    # ---------------------------------------------------------------- tasks and models
    Rule(
        "switch_task",
        "switch_task",
        (
            "(switch | change | go | move | turn) [on] (to | over to) [the] {figurine}",
            "(take | work on | let us do | let us try | next [is | up]) [the] {figurine}",
            "(switch | change) [the] " + _FIG_NOUN,
            "(next | another | different | other | new) " + _FIG_NOUN,
            "[the] {figurine} next",
        ),
    ),
    Rule(
        "load_model",
        "load_model",
        (
            "load [the] [" + _MODEL_ADJ + "] " + _MODEL_NOUN + " [for | of] [the] [{figurine}]",
            "(load | open | recall | retrieve | restore | bring up | pull up | fetch) [the] ["
            + _MODEL_ADJ
            + "] {figurine} ["
            + _MODEL_NOUN
            + "]",
        ),
    ),
    Rule(
        "load_known",
        "load_model",
        (
            "(use | take | recall | open | retrieve | get | restore | bring up | pull up) [the] "
            + _MODEL_ADJ
            + " "
            + _MODEL_NOUN,
            "(use | do | load) what you (learned | learnt) [before | last time]",
            "you (already | have already) (know | learned | learnt) (this | that | it)",
        ),
    ),
    Rule(
        "list_tasks",
        "list_tasks",
        (
            "(what | which) (tasks | figurines | models | skills | jobs | programs) (do you know"
            " | have you (learned | learnt) | are there | can you do | do you have"
            " | have you got [saved | stored])",
            "(list | show) [me] [all] [the] [" + _MODEL_ADJ[1:-1] + "] (tasks | figurines | models"
            " | skills) [[that] you (have learned | have learnt | learned | learnt | know | have)]",
            "what (can you glue | have you (learned | learnt) | do you know)",
            "what (have you got | do you have) (in memory | saved | stored)",
            "what you have (learned | learnt)",
        ),
    ),
    # ---------------------------------------------------------------- questions
    Rule(
        "ask_value",
        "ask_recommendation",
        (
            "(what | which) {parameter} [do | would | can | could] you [would] (recommend | suggest"
            " | propose | advise | reckon | use | go for | pick | choose)",
            "(what | which) {parameter} (is | would be | works) (best | ideal | right | good"
            " | better)",
            "(recommend | suggest | propose) [me] [a | the | some] [good] {parameter}",
            "what (is | would be) [the | a] (best | good | recommended | right | optimal | ideal"
            " | default | usual | standard | proper | suitable) {parameter}",
            "(what | which) {parameter} should " + _WHO + " (use | take | choose | set)",
        ),
    ),
    Rule(
        "ask_advice",
        "ask_recommendation",
        (
            "(any | your) (recommendation | suggestion | advice | recommendations | suggestions"
            " | tips | tip | ideas) [(for | on | about) [the] {parameter}]",
            "do you have [a | any] (recommendation | suggestion | advice | recommendations"
            " | suggestions) [for [the] {parameter}]",
            "what (do you | would you | you would | you) (recommend | suggest | propose | advise"
            " | reckon)",
            "(help me | can you help me) (choose | decide | pick)",
            "what should " + _WHO + " use",
            "(give me | i need | i want) [a] (recommendation | suggestion)",
            "(recommend | suggest) (something | a value)",
        ),
    ),
    Rule(
        "ask_speed",
        "ask_recommendation",
        ("how fast should (i | we | you) (go | glue | move)",),
        slots={"parameter": "speed_mm_s"},
    ),
    Rule(
        "accept_recommendation",
        "accept_recommendation",
        (
            "(use | take | accept | apply | go with | i will take | keep | set) [the | your | that]"
            " (recommendation | suggestion | recommended (value | values | {parameter} | settings"
            " | parameters) | default | defaults | default values | suggested value | suggested"
            " {parameter})",
            "as you (recommend | suggest | said | recommended | suggested)",
            "(use | take) the {parameter} you (said | suggested | recommended | proposed)",
            "(your | the | that) (recommendation | suggestion) (is fine | sounds good | is good)",
            "(i will | we will) (take | use | go with) (that | it | those | your advice)",
            "(use | take) (that | it | those) [value | values]",
            "(go with | use | take | do) what you (suggested | recommended | proposed | suggest"
            " | recommend | propose)",
        ),
    ),
    Rule(
        "status",
        "status",
        (
            "what (are you | you are) doing",
            "what is going on",
            "how far [along] are (you | we)",
            "(what is | tell me) [the | your] (status | state | progress)",
            "status [report]",
            "where are (we | you)",
            "are you (done | ready | finished)",
            "what (are you | you are) up to",
            "are you still (gluing | going | running | working | busy)",
            "have you (finished | done) [yet]",
            "is everything (okay | ok | alright | all right | fine)",
            "how (much longer | long) (will it take | is left | to go)",
        ),
    ),
    Rule(
        "status_parameter",
        "status",
        (
            "what is the (current | present | actual) {parameter} [now | at the moment]",
            "(what | which) {parameter} (is | are) [currently] (set | selected | configured"
            " | active | in use)",
            "(what | which) {parameter} (are we | are you | is it) (on | at | using | in | doing)",
            "what {parameter} have you got [set]",
        ),
    ),
    Rule(
        "status_glue",
        "status",
        (
            "how much glue [is left | do you have | is there]",
            "(is there | do you have) enough glue",
            "[what is the] glue level",
        ),
    ),
    Rule(
        "status_glue_points",
        "status",
        (
            "how many [glue] {glue_type} [will | would] [that | it | there] [be]",
            "how many [glue] {glue_type} (will | would) you (glue | lay | make | put)",
        ),
    ),
    Rule(
        "status_configuration",
        "status",
        (
            "(what | which) (are | is) the [current] (parameters | settings | configuration"
            " | setup)",
            "what (task | figurine) (is | are) (loaded | selected | active)",
            "how is [the | it] [task | gluing] (configured | set up) [at the moment | currently"
            " | right]",
        ),
    ),
    Rule(
        "help",
        "help",
        (
            "help [me]",
            "what can (i | you) (say | do | tell you) [to do]",
            "what (sort | kind) of things can (i | you) (say | do)",
            "i am lost",
            _WHO + " (need | want) [some] help [here]",
            "how does (this | it) work",
            "how (do | can) (i | we) (use | work) (this | it | you)",
            "(what are | list) [the] (options | commands)",
            "(what | which) (commands | options | words) (do you (understand | know | accept)"
            " | can i (use | say | give))",
            "i do not know what to (say | do)",
            "(options | commands)",
        ),
    ),
    Rule(
        "say_again",
        "say_again",
        (
            "what did you (say | ask | mean)",
            "(say | repeat) (that | it) (again | once more | one more time)",
            "repeat (that | what you said | the question | yourself)",
            "come again",
            "(i did not | i can not) (hear | understand | catch | get) [you | that | it]",
            "what was that",
            "(pardon | excuse me | sorry) [what]",
        ),
    ),
    # ---------------------------------------------------------------- the end
    Rule(
        "finish",
        "finish",
        (
            "(finish | quit | exit | goodbye | good bye | bye [bye] | farewell"
            " | see you [later | tomorrow])"
            " [for [today]]",
        ),
    ),
    Rule(
        "finish_done",
        "finish",
        (
            "(that is | that will be) all",
            "(no | nothing) more [tasks | work | gluing | for today]",
            _WHO + " (am | are) (done | finished | through) [for [today]]",
            "(done | finished)",
            "(that is | it is) enough [for [today]]",
            "enough [for [today]]",
            "call it a day",
            "[you can] (shut | power | switch) (down | off)",
            "(that is | that will be) it for [today | the day]",
            "[let us] wrap [it | things] up [there]",
            "that is me (done | finished) [for (today | the day)]",
            "(i am | we are) off [home]",
        ),
    ),
    Rule(
        "finish_session",
        "finish",
        (
            "(stop | end | close | finish | quit) [the] (session | conversation | dialogue | work"
            " for today)",
        ),
        priority=3,
    ),
)

#: A command or a setting said after a negation ("do not glue the head", "never start the job",
#: "do not use dots"): the rule matcher reads it as one of these refusals, of the negated rule's
#: priority (:meth:`apprentice.dialogue.nlu.rules.RuleMatcher.spans`), whose span is the negation
#: and the order's; a negated setting does not outrank a correction ("not thirty, twenty"). Not
#: among :data:`RULES`: they have no sentences of their own for the corpus, their template is
#: only the negation.
NEGATED: tuple[Rule, ...] = (
    Rule("negated_order", "deny", ("(do not | never | not)",)),
    Rule("negated_setting", "deny", ("(do not | never | not)",), priority=1),
)
