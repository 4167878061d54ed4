"""``apprentice kb``: query, validate, recommend and serve the knowledge base.

Examples::

    apprentice kb query "SELECT ?name WHERE { ?f a ap:Figurine ; ap:name ?name }"
    apprentice kb validate --figurine bear --part head --speed 30 --glue point --spacing 8
    apprentice kb recommend --glue point --figurine "figurine two"
    apprentice kb tasks --figurine bear --limit 20 --offset 40
    apprentice kb add-figurine cat --outline cat.json --material wood --alias kitty
    apprentice kb serve --port 8765
    apprentice kb --endpoint http://127.0.0.1:7878/query tasks     # a remote SPARQL server
    apprentice kb --endpoint http://127.0.0.1:8765/sparql --send-token set t --speed 20
    apprentice kb --connect tcp/127.0.0.1:7447 learned             # a running system's
    apprentice kb --connect tcp/127.0.0.1:7447 set t --speed 20    # signed with the token

The store is ``$APPRENTICE_KB``, else ``$APPRENTICE_HOME/kb``, else
``~/.local/share/apprentice/kb`` (``--store`` overrides). Exit status: 0 on success, 1 when
validation finds violations, 2 on a usage, SPARQL or store error.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from typing import Any

from apprentice.knowledge.backends import StoreUnavailable
from apprentice.knowledge.store import KnowledgeBase, default_store_path, rows
from apprentice.messages import TaskParameters

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``kb`` options and sub-commands to ``parser``."""
    parser.description = (
        "Query, validate, recommend and serve the knowledge base (the gluing ontology in a "
        "persistent RDF store). Exit status: 0 on success, 1 when validation finds violations, "
        "2 on a usage, SPARQL or store error."
    )
    parser.epilog = (
        "The ap:, rdf:, rdfs:, owl:, xsd: and skos: prefixes are predeclared in every query. "
        f"Default store: {default_store_path()}"
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--store", metavar="DIR", help="store directory (default: see below)")
    where.add_argument(
        "--endpoint",
        metavar="URL",
        help="use a remote SPARQL 1.1 query endpoint instead (e.g. http://host:7878/query)",
    )
    where.add_argument(
        "--connect",
        action="append",
        metavar="ENDPOINT",
        help="use the knowledge base of a running system through its knowledge unit "
        "('apprentice serve', e.g. tcp/127.0.0.1:7447): the store stays with the process that "
        "owns it; writes are signed with this user's token ($APPRENTICE_HOME/token)",
    )
    parser.add_argument(
        "--update-endpoint", metavar="URL", help="its update endpoint (default: .../update)"
    )
    parser.add_argument(
        "--send-token",
        action="store_true",
        help="send this user's token ($APPRENTICE_HOME/token) to the endpoint: an 'apprentice kb "
        "serve' endpoint accepts writes only with it",
    )
    sub = parser.add_subparsers(dest="kb_command", metavar="ACTION", required=True)

    q = sub.add_parser("query", help="run a SPARQL query and print the result")
    q.add_argument("sparql", help="the query text (or - to read it from standard input)")
    q.add_argument("--json", action="store_true", help="print the raw SPARQL JSON results")

    u = sub.add_parser("update", help="run a SPARQL update")
    u.add_argument("sparql", help="the update text (or - to read it from standard input)")

    for action, what in (("tasks", "the tasks' parameters"), ("learned", "the learned tasks")):
        listing = sub.add_parser(action, help=f"list {what}, a page at a time")
        listing.add_argument("--figurine", help="only those on this figurine (name or alias)")
        listing.add_argument(
            "--limit", type=_count, default=50, help="at most this many (default 50; 0: all)"
        )
        listing.add_argument("--offset", type=_count, default=0, help="skip this many first")
    sub.add_parser("figurines", help="list the figurines, their parts and aliases")

    f = sub.add_parser(
        "add-figurine",
        help="add a workpiece (or replace one) from its outline description",
        description=(
            "Add a workpiece to the knowledge base: its name, aliases, material and outline. "
            'The outline is a JSON file {"segments": [{"name": ..., "points": [[x, y], '
            '...]}, ...], "parts": {"head": ["head"], ...}} in mm (see docs/knowledge.md); '
            "the parts' path lengths are measured on it. A running session understands the new "
            "workpiece once it reloads its vocabulary."
        ),
    )
    f.add_argument("name", help="its identifier, e.g. cat")
    f.add_argument("--outline", required=True, metavar="FILE.json", help="outline description")
    f.add_argument("--material", required=True, help="wood, plastic or a new material")
    f.add_argument("--label", help="human-readable name (default: the name)")
    f.add_argument("--alias", action="append", default=[], help="another word for it (repeatable)")

    v = sub.add_parser(
        "validate", help="check task parameters against the SHACL shapes and explain"
    )
    _parameter_options(v)
    v.add_argument("--task", help="start from the stored parameters of this task")
    v.add_argument(
        "--partial", action="store_true", help="check only the values given (no missing ones)"
    )
    v.add_argument("--json", action="store_true", help="print the report as JSON")

    s = sub.add_parser("set", help="create a task or update its parameters")
    s.add_argument("task", help="task name")
    _parameter_options(s)

    r = sub.add_parser("recommend", help="recommended speed (and point spacing) for a glue type")
    r.add_argument("--glue", required=True, choices=["continuous", "point"], help="glue type")
    r.add_argument("--figurine", help="the workpiece (its material decides)")
    r.add_argument("--material", help="the material, if no figurine is given")
    r.add_argument("--json", action="store_true", help="print JSON")

    srv = sub.add_parser(
        "serve",
        help="serve the REST face (FastAPI + uvicorn)",
        description="Serve the REST face. Writes (PUT/DELETE /tasks, POST /update) need the "
        "header 'Authorization: Bearer TOKEN' with the token made at the first start in "
        "$APPRENTICE_HOME/token (mode 0600). Requests whose Host is not one of the allowed "
        "names, or whose Origin is another site's, are refused.",
    )
    srv.add_argument("--host", default="127.0.0.1", help="interface (default 127.0.0.1)")
    srv.add_argument("--port", type=int, default=8765, help="port (default 8765)")
    srv.add_argument(
        "--allow-host",
        action="append",
        default=[],
        metavar="NAME",
        help="a host name clients may use besides 127.0.0.1, localhost and ::1 (repeatable; "
        "needed when serving on another interface)",
    )
    srv.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="URL",
        help="an origin (http://host:port) whose web pages may call the server (repeatable)",
    )


def _parameter_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--figurine", help="figurine name or alias (figurine_one, 'the bear' ...)")
    p.add_argument("--part", help="part of the figurine (outline, head, body)")
    p.add_argument("--speed", type=float, metavar="MM_S", help="speed, mm/s")
    p.add_argument("--glue", choices=["continuous", "point"], help="glue type")
    p.add_argument("--spacing", type=float, metavar="MM", help="point spacing, mm")


def _parameters(args: argparse.Namespace) -> TaskParameters:
    return TaskParameters(
        figurine=args.figurine,
        part=args.part,
        speed_mm_s=args.speed,
        glue_type=args.glue,
        point_spacing_mm=args.spacing,
    )


def _open(args: argparse.Namespace) -> KnowledgeBase:
    if args.endpoint:
        token = None
        if args.send_token:
            from apprentice.auth import load_or_create_token

            token = load_or_create_token()
        return KnowledgeBase.remote(args.endpoint, args.update_endpoint, token=token)
    if args.connect:
        from apprentice.auth import load_or_create_token
        from apprentice.knowledge.service import BusBackend

        return KnowledgeBase(BusBackend(args.connect, token=load_or_create_token()))
    try:
        return KnowledgeBase.open(args.store)
    except StoreUnavailable as exc:
        raise StoreUnavailable(
            f"{exc} (a running session owns it? read it with --connect ENDPOINT of its "
            "'apprentice serve' process)"
        ) from exc


def run(args: argparse.Namespace) -> int:
    """Run the ``kb`` sub-command chosen in ``args``; returns the exit status.

    Errors (SPARQL, store, bad values) are raised to the ``apprentice`` command's handler, which
    says them in one line and exits with 2.
    """
    with _open(args) as kb:
        return _ACTIONS[args.kb_command](kb, args)


def _text(value: str) -> str:
    return sys.stdin.read() if value == "-" else value


def _query(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    result = kb.query(_text(args.sparql))
    if isinstance(result, str):
        print(result, end="")
    elif args.json:
        print(json.dumps(result, indent=2))
    elif "boolean" in result:
        print("yes" if result["boolean"] else "no")
    else:
        _table(result["head"]["vars"], rows(result))
    return 0


def _table(columns: list[str], data: list[dict[str, Any]]) -> None:
    cells = [[_cell(r.get(c)) for c in columns] for r in data]
    widths = [max([len(c), *(len(row[i]) for row in cells)]) for i, c in enumerate(columns)]
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)).rstrip())
    for row in cells:
        print("  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)).rstrip())
    print(f"({len(cells)} row{'s' if len(cells) != 1 else ''})")


def _cell(value: Any) -> str:
    if value is None:
        return ""
    text = str(value)
    return (
        "ap:" + text[len("https://w3id.org/apprentice/gluing#") :]
        if text.startswith("https://w3id.org/apprentice/gluing#")
        else text
    )


def _update(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    kb.update(_text(args.sparql))
    print("updated")
    return 0


def _count(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _page(kb: KnowledgeBase, args: argparse.Namespace, learned: bool) -> dict[str, Any]:
    page = {"figurine": args.figurine, "limit": args.limit or None, "offset": args.offset}
    total = kb.count_tasks(figurine=args.figurine, learned=learned)
    if args.limit and total > args.offset + args.limit:
        print(
            f"(tasks {args.offset + 1}-{args.offset + args.limit} of {total}; "
            f"--offset {args.offset + args.limit} for more)",
            file=sys.stderr,
        )
    return page


def _tasks(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    fields = ["task", "figurine", "part", "speed_mm_s", "glue_type", "point_spacing_mm"]
    page = _page(kb, args, learned=False)
    _table(fields, [t.model_dump() for t in kb.all_task_parameters(**page)])
    return 0


def _learned(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    fields = ["name", "model_path", "n_kernels", "adapted_from", "learned_at"]
    page = _page(kb, args, learned=True)
    _table(fields, [t.model_dump() for t in kb.learned_tasks(**page)])
    return 0


def _add_figurine(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    from apprentice.robot.figurines import Figurine, describe

    try:
        description = json.loads(open(args.outline, encoding="utf-8").read())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"--outline {args.outline}: {exc}") from None
    shape = Figurine.from_description(args.name, description)
    lengths = shape.part_lengths()
    kb.add_figurine(
        args.name,
        lengths,
        material=args.material,
        label=args.label,
        aliases=args.alias,
        geometry=json.dumps(describe(shape)),
    )
    parts = ", ".join(f"{p} {n:.0f} mm" for p, n in sorted(lengths.items()))
    print(f"added {args.name} ({args.material}; {parts})")
    return 0


def _figurines(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    data = [
        {**f, "aliases": ", ".join(f["aliases"]), "parts": ", ".join(f["parts"])}
        for f in kb.figurines()
    ]
    _table(["name", "label", "material", "parts", "aliases"], data)
    return 0


def _validate(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    from apprentice.knowledge.validation import Validator

    parameters = _parameters(args)
    if args.task:
        stored = kb.get_task_parameters(args.task)
        if stored is None:
            raise ValueError(f"--task {args.task!r}: no such task in {kb.location}")
        parameters = stored.merged(parameters)
    report = Validator(kb).validate(parameters, complete=not args.partial)
    if args.json:
        print(report.model_dump_json(indent=2))
    elif report.ok:
        print("valid: " + _describe(parameters))
    else:
        for v in report.violations:
            print(f"[{v.code}] {v.text}")
    return 0 if report.ok else 1


def _describe(p: TaskParameters) -> str:
    given = {k: v for k, v in p.model_dump().items() if v is not None}
    return ", ".join(f"{k}={v}" for k, v in given.items()) or "(no parameters)"


def _set(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    kb.set_task_parameters(args.task, _parameters(args))
    print(_describe(kb.get_task_parameters(args.task) or TaskParameters()))
    return 0


def _recommend(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    from apprentice.knowledge.recommend import recommend

    found = recommend(kb, args.glue, figurine=args.figurine, material=args.material)
    if args.json:
        print(json.dumps([r.model_dump() for r in found], indent=2))
        return 0
    if not found:
        print(f"no recommendation for {args.glue} gluing")
        return 0
    for r in found:
        on = f" on {r.material}" if r.material else ""
        print(
            f"{r.parameter}: {r.value:g} {r.unit} for {r.glue_type} gluing{on} "
            f"(admissible {r.minimum:g} to {r.maximum:g} {r.unit})"
        )
    return 0


def _serve(kb: KnowledgeBase, args: argparse.Namespace) -> int:
    import uvicorn

    from apprentice.auth import load_or_create_token, token_path
    from apprentice.knowledge.rest import LOOPBACK_HOSTS, create_app

    app = create_app(
        kb,
        token=load_or_create_token(),
        allowed_hosts=[*LOOPBACK_HOSTS, args.host, *args.allow_host],
        allowed_origins=args.allow_origin,
    )
    log.info(
        "serving %s on http://%s:%d (OpenAPI at /docs); writes need the token in %s",
        kb.location,
        args.host,
        args.port,
        token_path(),
    )
    # A query that cannot be stopped must not hold up SIGTERM: 2 s for open requests, then out.
    uvicorn.run(app, host=args.host, port=args.port, log_level="info", timeout_graceful_shutdown=2)
    return 0


_ACTIONS = {
    "query": _query,
    "update": _update,
    "tasks": _tasks,
    "learned": _learned,
    "figurines": _figurines,
    "add-figurine": _add_figurine,
    "validate": _validate,
    "set": _set,
    "recommend": _recommend,
    "serve": _serve,
}
