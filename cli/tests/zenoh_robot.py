"""A robot for `backend = "zenoh"`, written with PyPI's eclipse-zenoh and rosbags (nobody here
wrote either): it listens on a TCP endpoint, publishes its joint states as ROS 2
sensor_msgs/msg/JointState (CDR by rosbags' serializer) on the rmw_zenoh key of
/<ns>/joint_states, answers each command with a new state, and checks every command message
with rosbags' deserializer and every attachment with zenoh's own deserializer.

usage: zenoh_robot.py ENDPOINT NAMESPACE JOINTS SUMMARY.json [--silent-after S] [--nan-after S]
                      [--duration S]

JOINTS is a comma-separated list of joint names. The plant: each joint integrates its effort
command (unit inertia, viscous damping 2), positions start at 0.1 rad. Until the first command
arrives it publishes its state every 10 ms, so the controller's activation sees one.
--silent-after stops publishing states S seconds after the first command; --nan-after
publishes a NaN position for the second joint from then on. On SIGINT, SIGTERM or --duration it
writes SUMMARY.json: commands seen, decode errors, the last command, the diagnostics texts.
"""

import json
import math
import signal
import sys
import threading
import time

import numpy as np
import zenoh
from rosbags.typesys import Stores, get_typestore

endpoint, ns, joints, summary_path = sys.argv[1], sys.argv[2].strip("/"), sys.argv[3].split(","), sys.argv[4]
opts = dict(zip(sys.argv[5::2], (float(v) for v in sys.argv[6::2])))
ts = get_typestore(Stores.ROS2_JAZZY)


def type_key(msgtype):
    """rmw_zenoh's type part of a key: the DDS type name and the type hash, both computed here
    (the hash by rosbags from the Jazzy type description), not copied from Spinal."""
    pkg, kind, name = msgtype.split("/")
    return f"{pkg}::{kind}::dds_::{name}_/{ts.hash_rihs01(msgtype)}"


JOINT_STATE = type_key("sensor_msgs/msg/JointState")
STRING = type_key("std_msgs/msg/String")
JointState = ts.types["sensor_msgs/msg/JointState"]
Header = ts.types["std_msgs/msg/Header"]
Time = ts.types["builtin_interfaces/msg/Time"]

conf = zenoh.Config()
conf.insert_json5("mode", '"peer"')
conf.insert_json5("listen/endpoints", json.dumps([endpoint]))
conf.insert_json5("scouting/multicast/enabled", "false")
session = zenoh.open(conf)
prefix = f"0/{ns}/" if ns else "0/"
state_pub = session.declare_publisher(prefix + "joint_states/" + JOINT_STATE)

lock = threading.Lock()
pos = np.full(len(joints), 0.1)
vel = np.zeros(len(joints))
summary = {"commands": 0, "decode_errors": [], "attachment_errors": [], "sequences": [],
           "last_command": None, "diagnostics": [], "states": 0}
first_command = [None]
last_t = [None]
done = threading.Event()


def publish_state():
    now = time.monotonic()
    t0 = first_command[0]
    if t0 is not None and now - t0 >= opts.get("--silent-after", math.inf):
        return
    p = pos.copy()
    if t0 is not None and now - t0 >= opts.get("--nan-after", math.inf):
        p[1] = math.nan
    sec, frac = divmod(time.time(), 1.0)
    msg = JointState(header=Header(stamp=Time(sec=int(sec), nanosec=int(frac * 1e9)), frame_id=""),
                     name=list(joints), position=p, velocity=vel.copy(),
                     effort=np.zeros(len(joints)))
    state_pub.put(bytes(ts.serialize_cdr(msg, JointState.__msgtype__)))
    summary["states"] += 1


def check_attachment(sample, into):
    att = sample.attachment
    if att is None:
        into.append("no attachment")
        return None
    raw = att.to_bytes()
    try:
        seq, stamp, gid = zenoh.ext.z_deserialize(tuple[zenoh.ext.Int64, zenoh.ext.Int64, list[zenoh.ext.UInt8]], att)
    except Exception as e:  # noqa: BLE001
        into.append(f"attachment {raw.hex()}: {e}")
        return None
    if len(gid) != 16 or len(raw) != 33:
        into.append(f"attachment of {len(raw)} bytes, gid of {len(gid)}")
    if abs(stamp / 1e9 - time.time()) > 60:
        into.append(f"source timestamp {stamp} is not now")
    return seq


def on_command(sample):
    with lock:
        seq = check_attachment(sample, summary["attachment_errors"])
        try:
            m = ts.deserialize_cdr(bytes(sample.payload.to_bytes()), JointState.__msgtype__)
        except Exception as e:  # noqa: BLE001
            summary["decode_errors"].append(str(e))
            return
        names = list(m.name)
        if any(n not in joints for n in names):
            summary["decode_errors"].append(f"unknown joints {names}")
            return
        if len(m.effort) != len(names):
            summary["decode_errors"].append(f"{len(names)} names, {len(m.effort)} efforts")
            return
        now = time.monotonic()
        if first_command[0] is None:
            first_command[0] = now
        dt = 0.0 if last_t[0] is None else min(now - last_t[0], 0.01)
        last_t[0] = now
        for n, e in zip(names, m.effort):
            k = joints.index(n)
            vel[k] += dt * (e - 2.0 * vel[k])
            pos[k] += dt * vel[k]
        summary["commands"] += 1
        if seq is not None:
            summary["sequences"].append(seq)
        summary["last_command"] = {n: float(e) for n, e in zip(names, m.effort)}
        publish_state()


def on_diagnostics(sample):
    try:
        text = ts.deserialize_cdr(bytes(sample.payload.to_bytes()), "std_msgs/msg/String").data
    except Exception as e:  # noqa: BLE001
        text = f"undecodable: {e}"
    with lock:
        summary["diagnostics"].append(text)


cmd_sub = session.declare_subscriber(prefix + "joint_commands/" + JOINT_STATE, on_command)
diag_sub = session.declare_subscriber(prefix + "spinal/diagnostics/" + STRING, on_diagnostics)
signal.signal(signal.SIGINT, lambda *_: done.set())
signal.signal(signal.SIGTERM, lambda *_: done.set())
print("robot listening", flush=True)
end = time.monotonic() + opts.get("--duration", 120.0)
while not done.is_set() and time.monotonic() < end:
    with lock:
        if first_command[0] is None:
            publish_state()
    done.wait(0.01)
time.sleep(0.2)
with lock:
    seqs = summary.pop("sequences")
    summary["sequences_increase"] = all(b > a for a, b in zip(seqs, seqs[1:]))
    with open(summary_path, "w") as f:
        json.dump(summary, f)
session.close()
