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
