"""How bus traffic looks on a network: key expressions and schema-tagged JSON payloads.

Standard library only, so that a process without the project's dependencies (the ROS bridge on
Debian's Python) reads the same wire format as the units do.

Every bus topic ``T`` is the Zenoh key ``<namespace>/topic/T`` and every service ``S`` the key
``<namespace>/service/S``. A payload is the message's JSON (:meth:`apprentice.messages.Message.
to_json`); its encoding is ``application/json;<schema>``, where the schema names the message type
(``apprentice.messages.RobotState``), so a receiver checks that what it got is what the topic
carries before parsing it. A service's error reply is ``{"error": "<sentence>"}`` with the schema
:data:`ERROR_SCHEMA`.

>>> topic_key("robot/state")
'apprentice/topic/robot/state'
>>> encoding_of("apprentice.messages.Prompt")
'application/json;apprentice.messages.Prompt'
>>> schema_of("application/json;apprentice.messages.Prompt")
'apprentice.messages.Prompt'
"""

from __future__ import annotations

import json
from collections.abc import Sequence

__all__ = [
    "DEFAULT_NAMESPACE",
    "ERROR_SCHEMA",
    "JSON",
    "encoding_of",
    "process_key",
    "schema_of",
    "service_key",
    "topic_key",
    "topic_of",
    "zenoh_settings",
]

DEFAULT_NAMESPACE = "apprentice"
"""First chunk of every key; another namespace keeps two systems on one network apart."""

JSON = "application/json"
"""The MIME type of every payload."""

ERROR_SCHEMA = "apprentice.wire.Error"
"""Schema of a service's error reply."""


def topic_key(topic: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """The key expression of bus topic ``topic``."""
    return f"{namespace}/topic/{topic}"


def topic_of(key: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """The bus topic of key ``key`` (inverse of :func:`topic_key`).

    Raises
    ------
    ValueError
        If ``key`` is not a topic key of ``namespace``.
    """
    prefix = f"{namespace}/topic/"
    if not key.startswith(prefix):
        raise ValueError(f"{key!r} is not a topic key of namespace {namespace!r}")
    return key[len(prefix) :]


def service_key(service: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """The key expression of bus service ``service``."""
    return f"{namespace}/service/{service}"


def process_key(name: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """The liveliness key a process declares while it is on the network."""
    return f"{namespace}/process/{name}"


def encoding_of(schema: str) -> str:
    """The encoding string of a payload of schema ``schema``."""
    return f"{JSON};{schema}"


def schema_of(encoding: str) -> str | None:
    """The schema named by an encoding string, or None if it is not schema-tagged JSON."""
    mime, _, schema = str(encoding).partition(";")
    return schema or None if mime == JSON else None


def zenoh_settings(
    listen: Sequence[str] = (), connect: Sequence[str] = (), *, mode: str = "peer"
) -> list[tuple[str, str]]:
    """The Zenoh configuration of a process of the system, as (key, JSON5 value) pairs.

    Multicast scouting is off so that processes meet only through the endpoints given: two
    systems on one machine (two test runs, say) never join each other's network by accident.
    Gossip is on: a process learns from the one it connects to where the others listen, and
    connects to them directly, so that the processes form a mesh and the loss of one (the
    robot's) does not part the others. A process given no ``listen`` endpoint listens on a free
    port (of the loopback interface if it connects over loopback). A process that connects keeps
    retrying, every 50 to 200 ms, so a restarted listener is joined again.

    >>> dict(zenoh_settings(connect=["tcp/127.0.0.1:7447"]))["listen/endpoints"]
    '["tcp/127.0.0.1:0"]'
    """
    settings = [
        ("mode", json.dumps(mode)),
        ("scouting/multicast/enabled", "false"),
        ("scouting/gossip/enabled", "true"),
    ]
    if not listen and mode == "peer":
        loopback = all("/127.0.0.1:" in e or "/localhost:" in e for e in connect)
        listen = ["tcp/127.0.0.1:0" if loopback else "tcp/[::]:0"]
    if listen:
        settings.append(("listen/endpoints", json.dumps(list(listen))))
    if connect:
        retry = {"period_init_ms": 50, "period_max_ms": 200, "period_increase_factor": 1.5}
        settings += [
            ("connect/endpoints", json.dumps(list(connect))),
            ("connect/timeout_ms", "-1"),
            ("connect/exit_on_failure", "false"),
            ("connect/retry", json.dumps(retry)),
        ]
    return settings
