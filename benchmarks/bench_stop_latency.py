"""Stop latency: from the end of a spoken "stop" to the stop order on the bus.

Each trial is a stop order ("stop", "stop the robot", "emergency stop") said by one voice of
espeak-ng's test voices or of Flite's (held apart), framed by a quiet room (-60 dBFS noise):
0.5 s before, 1.2 s after. The audio is fed frame by frame (32 ms) to the live microphone's
end-pointer (:class:`apprentice.speech.vad.SileroEndpointer`, 0.2 s hangover), as the
microphone thread does; when it closes the utterance, the recogniser's pipeline understands it
and its sentence is published as an ``Utterance`` on a real bus, where the NLU unit turns it into
the stop frame. The latency of a trial is

    (end-pointer's end - true end of the speech, in audio time)
    + wall time of the VAD on the closing frame + of the pipeline + of the bus until the stop
      frame arrives,

the true end being the last sample within 40 dB of the speech's peak. Printed per recogniser:
median, 90th percentile, and how many stops were taken. The recognisers: Whisper (the default)
and pocketsphinx's grammar search (what a pocketsphinx stop spotter in front of Whisper would
give for the stops it takes).

    .venv/bin/python benchmarks/bench_stop_latency.py        # about 2 min; machine may be shared
"""

from __future__ import annotations

import asyncio
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from _timing import table
from apprentice.bus import Bus
from apprentice.dialogue.frame import FRAME_TOPIC
from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.nlu_unit import NLUUnit
from apprentice.messages import Utterance, topics
from apprentice.speech.audio import to_mono_16k, to_pcm16
from apprentice.speech.flite import FLITE_VOICES, FliteSynthesiser, FliteVoice
from apprentice.speech.pipeline import SpeechPipeline
from apprentice.speech.tts import Synthesiser, Voice
from apprentice.speech.vad import FRAME, SileroEndpointer
from apprentice.speech.voices import TEST_VOICES

RATE = 16000
ORDERS = ("stop", "stop the robot", "emergency stop")
#: The goal of issue 15.
GOAL_S = 0.300


def trials(rng: np.random.Generator) -> list[tuple[str, str, np.ndarray, float]]:
    """(voice label, order, 16 kHz audio, true end of speech in s) for every voice and order."""
    espeak, flite = Synthesiser(), FliteSynthesiser()
    voices = [(v, espeak, Voice(v, speed=170)) for v in TEST_VOICES]
    voices += [(f"flite:{v}", flite, FliteVoice(v)) for v in FLITE_VOICES]
    out = []
    for label, synth, voice in voices:
        for order in ORDERS:
            x, rate = synth.synthesise(order, voice)
            x = to_mono_16k(x, rate)
            loud = np.nonzero(np.abs(x) > 0.01 * np.abs(x).max())[0]
            lead = int(0.5 * RATE)
            room = rng.standard_normal(lead + x.size + int(1.2 * RATE)).astype(np.float32) * 1e-3
            room[lead : lead + x.size] += x
            out.append((label, order, room, (lead + loud[-1] + 1) / RATE))
    return out


def endpoint(samples: np.ndarray) -> tuple[np.ndarray, float, float] | None:
    """Run the end-pointer over ``samples``; (utterance, end time in audio s, wall s of the
    closing frame's VAD), or None if no utterance closed."""
    ep, pcm, speech = SileroEndpointer(), to_pcm16(samples), []
    for k in range(0, samples.size - FRAME + 1, FRAME):
        t0 = time.perf_counter()
        out = ep.process(pcm[2 * k : 2 * (k + FRAME)])
        vad_s = time.perf_counter() - t0
        if out is not None:
            speech.append(np.frombuffer(out, np.int16))
        if speech and not ep.in_speech:
            return np.concatenate(speech).astype(np.float32) / 32768, ep.speech_end, vad_s
    return None


async def to_bus(text: str, bus: Bus, frames: asyncio.Queue) -> tuple[float, bool]:
    """Publish ``text`` as the recogniser's utterance; wall s until its frame is on the bus,
    and whether it is a stop."""
    t0 = time.perf_counter()
    bus.publish(topics.UTTERANCE, Utterance(text=text, source="asr"))
    frame = await asyncio.wait_for(frames.get(), 5.0)
    return time.perf_counter() - t0, frame.intent == "stop"


async def main() -> int:
    nlu = NLU()
    pipelines = {
        "whisper": SpeechPipeline(search="whisper"),
        "pocketsphinx grammar": SpeechPipeline(search="grammar"),
    }
    for p in pipelines.values():  # load models before timing
        p.understand(np.zeros(RATE, np.float32) + 1e-2 * np.sin(np.arange(RATE)), RATE)
    bus = Bus()
    await bus.start()
    frames: asyncio.Queue = asyncio.Queue()
    bus.subscribe(FRAME_TOPIC, frames.put_nowait, inline=True, name="bench")
    unit = NLUUnit(bus, nlu)
    await unit.start()
    latencies: dict[str, list[float]] = {name: [] for name in pipelines}
    taken = dict.fromkeys(pipelines, 0)
    runs = trials(np.random.default_rng(7))
    for label, order, samples, true_end in runs:
        cut = endpoint(samples)
        if cut is None:
            print(f"{label} {order!r}: the end-pointer closed no utterance")
            continue
        utterance, end_s, vad_s = cut
        for name, pipeline in pipelines.items():
            t0 = time.perf_counter()
            text = pipeline.understand(utterance, RATE).text
            recognise_s = time.perf_counter() - t0
            bus_s, stop = await to_bus(text or "pardon", bus, frames)
            if stop:
                taken[name] += 1
                latencies[name].append(end_s - true_end + vad_s + recognise_s + bus_s)
            print(f"{label:14s} {order!r:18s} {name:22s} heard {text!r:22s} end-pointer "
                  f"+{end_s - true_end:.3f} s, recognition {recognise_s:.3f} s, bus "
                  f"{1000 * bus_s:.1f} ms", flush=True)  # fmt: skip
    await unit.stop()
    await bus.stop()
    rows = []
    for name, values in latencies.items():
        v = np.array(values) if values else np.array([np.nan])
        rows.append((name, f"{taken[name]} of {len(runs)}", f"{1000 * np.median(v):.0f}",
                     f"{1000 * np.percentile(v, 90):.0f}",
                     "met" if np.median(v) <= GOAL_S else "NOT met"))  # fmt: skip
    print()
    print(table(rows, ("recogniser", "stops taken", "median ms", "p90 ms", "goal <= 300 ms")))
    print("(wall times on a machine that may be shared; the end-pointer's part is audio time)")
    return 0


if __name__ == "__main__":
    sys.exit(asyncio.run(main()))
