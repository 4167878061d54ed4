"""Benchmark: the bus across processes (Zenoh, loopback) beside the in-process bus.

A *sender* streams :class:`~apprentice.messages.RobotState` at 50 Hz from a thread of its own (as
the robot's state thread does) and, every fifth cycle, right after a state, an urgent stop (an
urgent :class:`~apprentice.messages.Alarm`, what the watchdog sends). A *receiver* takes both
from inboxes on its event loop, as the dialogue takes its input. Each message carries the
sender's ``time.monotonic()`` (one clock for every process of a Linux machine); the latency is
publish -> taken from the inbox. At the end the sender says how many it sent, so a lost message
shows. The goal: stop p99 <= 5 ms under the 50 Hz stream, and no state lost.

* ``zenoh``: the sender is another process (this script, ``--role sender``) connected to the
  receiver's endpoint on a free loopback port;
* ``in-process``: sender thread and receiver in one process, on the embedded transport.

    .venv/bin/python benchmarks/bench_bus.py                  # 0.5 min per transport
    .venv/bin/python benchmarks/bench_bus.py --minutes 10     # the 10-minute stream

Figures are from a shared 2-core machine: the load average is printed beside them.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import socket
import subprocess
import sys
import threading
import time

import numpy as np
from tqdm import tqdm

from apprentice.bus import Bus
from apprentice.messages import Alarm, Prompt, RobotState, topics

RATE_HZ = 50.0
STOP_EVERY = 5  # cycles: a stop at 10 Hz


def _state(now: float) -> RobotState:
    return RobotState(
        stamp=now,
        heartbeat=now,
        joint_positions=(0.1, -0.2, 0.3, -1.2, 0.0, 0.9, 0.0),
        joint_velocities=(0.0,) * 7,
        tool_position=(0.5, 0.0, 0.3),
        glue_level_ml=40.0,
    )


def stream(bus: Bus, seconds: float) -> tuple[int, int]:
    """Publish states at 50 Hz and a stop every fifth cycle for ``seconds``; (states, stops)."""
    period = 1.0 / RATE_HZ
    start = time.monotonic()
    states = stops = 0
    while True:
        due = start + states * period
        delay = due - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        now = time.monotonic()
        if now - start >= seconds:
            return states, stops
        bus.publish(topics.ROBOT_STATE, _state(now))
        states += 1
        if states % STOP_EVERY == 0:
            sent = time.monotonic()
            bus.publish(
                topics.ALARM,
                Alarm(source="bench", kind="stop", message="stop", details={"sent": sent}),
            )
            stops += 1


async def receive(bus: Bus, seconds: float, done: asyncio.Future | None = None) -> dict:
    """Take states and stops from inboxes until the sender's count arrives (or ``done``)."""
    states = bus.subscribe(topics.ROBOT_STATE, name="bench-states")
    stops = bus.subscribe(topics.ALARM, name="bench-stops")
    report = bus.subscribe(topics.PROMPT, name="bench-report")
    state_lat: list[float] = []
    stop_lat: list[float] = []

    async def take_states():
        async for d in states:
            state_lat.append(time.monotonic() - d.message.stamp)

    async def take_stops():
        async for d in stops:
            stop_lat.append(time.monotonic() - d.message.details["sent"])

    tasks = [asyncio.ensure_future(take_states()), asyncio.ensure_future(take_stops())]
    with tqdm(total=round(seconds), desc="streaming", unit="s") as bar:
        started = time.monotonic()
        waiter = asyncio.ensure_future(report.get()) if done is None else done
        while not waiter.done():
            await asyncio.sleep(0.5)
            bar.n = min(round(time.monotonic() - started), bar.total)
            bar.refresh()
        result = waiter.result()
    await asyncio.sleep(0.5)  # what is still in flight
    for t in tasks:
        t.cancel()
    sent_states, sent_stops = (
        map(int, result.message.text.split()) if hasattr(result, "message") else result
    )
    return {
        "sent_states": sent_states,
        "sent_stops": sent_stops,
        "state_lat": np.array(state_lat),
        "stop_lat": np.array(stop_lat),
        "dropped": states.dropped + stops.dropped,
    }


async def in_process(seconds: float) -> dict:
    async with Bus() as bus:
        loop = asyncio.get_running_loop()
        done = loop.create_future()

        def run():
            counts = stream(bus, seconds)
            loop.call_soon_threadsafe(done.set_result, counts)

        receiving = asyncio.ensure_future(receive(bus, seconds, done))
        await asyncio.sleep(0.1)
        threading.Thread(target=run, daemon=True).start()
        return await receiving


async def across_processes(seconds: float) -> dict:
    from apprentice.zenoh_transport import ZenohTransport

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    endpoint = f"tcp/127.0.0.1:{port}"
    async with Bus(ZenohTransport(listen=[endpoint], name="bench-receiver")) as bus:
        receiving = asyncio.ensure_future(receive(bus, seconds))
        sender = subprocess.Popen(
            [
                sys.executable,
                __file__,
                "--role",
                "sender",
                "--connect",
                endpoint,
                "--minutes",
                str(seconds / 60),
            ]
        )
        try:
            return await receiving
        finally:
            sender.wait(timeout=30)


async def sender_main(endpoint: str, seconds: float) -> None:
    from apprentice.zenoh_transport import ZenohTransport

    async with Bus(ZenohTransport(connect=[endpoint], name="bench-sender")) as bus:
        for topic in (topics.ROBOT_STATE, topics.ALARM, topics.PROMPT):
            await bus.transport.wait_for_subscriber(topic, timeout=30)
        states, stops = await asyncio.to_thread(stream, bus, seconds)
        bus.publish(topics.PROMPT, Prompt(text=f"{states} {stops}"))
        await asyncio.sleep(0.5)


def _ms(values: np.ndarray, q: float) -> str:
    return f"{1000 * np.percentile(values, q):.2f}" if len(values) else "-"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=0.5, help="stream length per transport")
    parser.add_argument(
        "--transport", choices=("both", "zenoh", "in-process"), default="both", help="what to run"
    )
    parser.add_argument(
        "--role", choices=("receiver", "sender"), default="receiver", help=argparse.SUPPRESS
    )
    parser.add_argument("--connect", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if not args.minutes > 0:
        parser.error(f"--minutes must be > 0, got {args.minutes}")
    seconds = 60.0 * args.minutes
    if args.role == "sender":
        asyncio.run(sender_main(args.connect, seconds))
        return 0
    load_before = os.getloadavg()
    results = {}
    if args.transport in ("both", "zenoh"):
        results["zenoh (2 processes)"] = asyncio.run(across_processes(seconds))
    if args.transport in ("both", "in-process"):
        results["in-process"] = asyncio.run(in_process(seconds))
    load_after = os.getloadavg()
    print(
        f"\n{args.minutes:g} min per transport at {RATE_HZ:.0f} Hz, a stop every "
        f"{STOP_EVERY} states; load average (1, 5, 15 min) before "
        f"{', '.join(f'{x:.2f}' for x in load_before)}, after "
        f"{', '.join(f'{x:.2f}' for x in load_after)} on {os.cpu_count()} cores\n"
    )
    rows = []
    for name, r in results.items():
        lost_states = r["sent_states"] - len(r["state_lat"])
        lost_stops = r["sent_stops"] - len(r["stop_lat"])
        rows.append(
            (
                name,
                f"{_ms(r['stop_lat'], 50)} / {_ms(r['stop_lat'], 99)} / {_ms(r['stop_lat'], 100)}",
                f"{_ms(r['state_lat'], 50)} / {_ms(r['state_lat'], 99)}",
                f"{len(r['state_lat'])}/{r['sent_states']}",
                str(lost_states),
                str(lost_stops),
            )
        )
    from _timing import table

    print(
        table(
            rows,
            (
                "transport",
                "stop ms median/p99/max",
                "state ms median/p99",
                "states recv/sent",
                "states lost",
                "stops lost",
            ),
        )
    )
    if len(results) == 2:
        z, p = results.values()
        print(
            f"\nzenoh / in-process, stop p99: "
            f"{np.percentile(z['stop_lat'], 99) / np.percentile(p['stop_lat'], 99):.1f}x"
        )
    zenoh = results.get("zenoh (2 processes)")
    if zenoh is not None:
        p99 = 1000 * np.percentile(zenoh["stop_lat"], 99)
        print(
            f"goal: stop p99 <= 5 ms across processes: {'met' if p99 <= 5 else 'NOT met'} "
            f"({p99:.2f} ms)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
