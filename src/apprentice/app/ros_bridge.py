"""The ROS bridge: the apprentice's topics on a ROS 1 master, in a process of its own.

``apprentice ros-bridge --connect ENDPOINT`` runs this module on Debian's Python (where rospy
is; see :mod:`apprentice.app.commands.ros_bridge`). It joins the system's Zenoh network like any
other process and a ROS master (``ROS_MASTER_URI``) as the node ``/apprentice_bridge``:

==================================  ==========================  ===============================
ROS name                            ROS type                    bus
==================================  ==========================  ===============================
``/joint_states`` (published)       sensor_msgs/JointState      ``robot/state`` (50 Hz)
``/apprentice/task_state`` (pub.)   std_msgs/String (JSON)      ``knowledge/active_task``
                                                                (the state publisher, 1 Hz)
``/apprentice/dialogue/prompt``     std_msgs/String             ``dialogue/prompt``
(published)
``/apprentice/operator/utterance``  std_msgs/String             ``operator/utterance``
(subscribed)
``/apprentice/stop`` (service)      std_srvs/Trigger            ``robot/stop``
==================================  ==========================  ===============================

It imports only the standard library, ``zenoh``, ROS 1's Python packages and
:mod:`apprentice.wire` (the key expressions and schema tags), so it needs none of the project's
dependencies. A malformed message from either side is logged and dropped.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import threading
import time

from apprentice import wire

__all__ = ["JOINT_NAMES", "Bridge", "main"]

log = logging.getLogger("apprentice.ros_bridge")

#: the arm's joints, as in the shipped URDF (``apprentice.robot.demonstration.JOINT_NAMES``)
JOINT_NAMES = tuple(f"lbr_iiwa_joint_{i}" for i in range(1, 8))

#: schema tags of what the bridge sends (``Message.schema_name()`` of the types)
UTTERANCE_SCHEMA = "apprentice.messages.Utterance"
STOP_REQUEST_SCHEMA = "apprentice.messages.StopRequest"
STOP_RESPONSE_SCHEMA = "apprentice.messages.StopResponse"

ROBOT_STATE, ACTIVE_TASK = "robot/state", "knowledge/active_task"
PROMPT, UTTERANCE, ROBOT_STOP = "dialogue/prompt", "operator/utterance", "robot/stop"


class Bridge:
    """The two networks joined: Zenoh subscribers feed ROS publishers, and back.

    Parameters
    ----------
    connect : list of str
        Zenoh endpoints of the system.
    namespace : str
        The system's key namespace.
    stop_timeout_s : float
        How long ``/apprentice/stop`` waits for the robot's answer, s.
    """

    def __init__(
        self,
        connect: list[str],
        namespace: str = wire.DEFAULT_NAMESPACE,
        stop_timeout_s: float = 2.0,
    ) -> None:
        import rospy
        import zenoh
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        from std_srvs.srv import Trigger

        self.rospy, self.zenoh = rospy, zenoh
        self.namespace = namespace
        self.stop_timeout_s = float(stop_timeout_s)
        self._JointState, self._String = JointState, String
        self.forwarded = {ROBOT_STATE: 0, ACTIVE_TASK: 0, PROMPT: 0, UTTERANCE: 0}
        self.dropped = 0
        config = zenoh.Config()
        for key, value in wire.zenoh_settings(connect=connect):
            config.insert_json5(key, value)
        self.session = zenoh.open(config)
        self._token = self.session.liveliness().declare_token(
            wire.process_key("ros-bridge", namespace)
        )
        self.joint_states = rospy.Publisher("/joint_states", JointState, queue_size=50)
        self.task_state = rospy.Publisher(
            "/apprentice/task_state", String, queue_size=5, latch=True
        )
        self.prompts = rospy.Publisher("/apprentice/dialogue/prompt", String, queue_size=20)
        self._utterance_key = wire.topic_key(UTTERANCE, namespace)
        self._subscribers = [
            self._subscribe(ROBOT_STATE, "apprentice.messages.RobotState", self._joint_state),
            self._subscribe(ACTIVE_TASK, "apprentice.messages.ActiveTask", self._task_state),
            self._subscribe(PROMPT, "apprentice.messages.Prompt", self._prompt),
        ]
        rospy.Subscriber("/apprentice/operator/utterance", String, self._utterance)
        self.stop_service = rospy.Service("/apprentice/stop", Trigger, self._stop)

    # -- Zenoh -> ROS

    def _subscribe(self, topic: str, schema: str, convert):
        def on_sample(sample) -> None:
            try:
                if wire.schema_of(str(sample.encoding)) != schema:
                    raise ValueError(f"expected {schema}, got {sample.encoding}")
                convert(json.loads(sample.payload.to_bytes()))
                self.forwarded[topic] += 1
            except Exception as exc:  # one bad message never stops the bridge
                self.dropped += 1
                log.error("%s: dropped a message: %s", topic, exc)

        return self.session.declare_subscriber(wire.topic_key(topic, self.namespace), on_sample)

    def _joint_state(self, state: dict) -> None:
        msg = self._JointState()
        msg.header.stamp = self.rospy.Time.now()
        msg.header.frame_id = "lbr_iiwa_link_0"
        msg.name = list(JOINT_NAMES)
        msg.position = [float(v) for v in state["joint_positions"]]
        msg.velocity = [float(v) for v in state["joint_velocities"]]
        if len(msg.position) != len(JOINT_NAMES):
            raise ValueError(f"{len(msg.position)} joint positions, {len(JOINT_NAMES)} expected")
        self.joint_states.publish(msg)

    def _task_state(self, beat: dict) -> None:
        self.task_state.publish(self._String(data=json.dumps(beat, sort_keys=True)))

    def _prompt(self, prompt: dict) -> None:
        self.prompts.publish(self._String(data=str(prompt["text"])))

    # -- ROS -> Zenoh

    def _utterance(self, msg) -> None:
        text = msg.data.strip()
        if not text:
            log.warning("/apprentice/operator/utterance: ignored an empty line")
            return
        payload = json.dumps({"text": text, "source": "ros", "confidence": 1.0})
        self.session.put(
            self._utterance_key,
            payload,
            encoding=self.zenoh.Encoding(wire.encoding_of(UTTERANCE_SCHEMA)),
        )
        self.forwarded[UTTERANCE] += 1

    def _stop(self, _request):
        from std_srvs.srv import TriggerResponse

        done = threading.Event()
        answer: list = []

        def on_reply(reply) -> None:
            answer.append(reply)

        request = {"reason": "/apprentice/stop called", "source": "ros-bridge", "urgent": True}
        self.session.get(
            wire.service_key(ROBOT_STOP, self.namespace),
            self.zenoh.handlers.Callback(on_reply, done.set),
            payload=json.dumps(request),
            encoding=self.zenoh.Encoding(wire.encoding_of(STOP_REQUEST_SCHEMA)),
            priority=self.zenoh.Priority.REAL_TIME,
            express=True,
            timeout=self.stop_timeout_s,
        )
        done.wait(self.stop_timeout_s + 1)
        if not answer:
            return TriggerResponse(success=False, message="no robot answered robot/stop")
        reply = answer[0]
        if reply.ok is None:
            return TriggerResponse(
                success=False, message=reply.err.payload.to_bytes().decode(errors="replace")
            )
        response = json.loads(reply.ok.payload.to_bytes())
        return TriggerResponse(success=bool(response["stopped"]), message=response["message"])

    def close(self) -> None:
        """Leave the Zenoh network."""
        self.session.close()


def main(argv: list[str] | None = None) -> int:
    """Run the bridge until the ROS node is shut down (Ctrl-C, SIGTERM, rosnode kill)."""
    parser = argparse.ArgumentParser(
        prog="apprentice ros-bridge", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--connect", action="append", required=True, metavar="ENDPOINT")
    parser.add_argument("--namespace", default=wire.DEFAULT_NAMESPACE)
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )
    import rospy

    try:
        rospy.init_node("apprentice_bridge", anonymous=False)
    except Exception as exc:
        print(f"apprentice ros-bridge: cannot reach the ROS master: {exc}", file=sys.stderr)
        return 2
    bridge = Bridge(args.connect, args.namespace)
    master = os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
    print(f"apprentice ros-bridge: ready (ROS master {master})", flush=True)
    started = time.monotonic()
    try:
        rospy.spin()
    finally:
        log.info(
            "forwarded %s in %.0f s, dropped %d",
            bridge.forwarded,
            time.monotonic() - started,
            bridge.dropped,
        )
        bridge.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
