"""A stock ROS 2 participant and encircle on one domain, both with cyclonedds's default
configuration (no ``CYCLONEDDS_URI``: multicast discovery on the default interface, as
ROS 2 with ``rmw_cyclonedds_cpp`` runs). The default interface must not reach beyond
this machine, so the whole exchange runs in a fresh network namespace whose only
interface is the loopback one (``unshare -n``; needs root or user namespaces).

The stock side publishes the poses with ROS 2's sensor-data QoS (best effort, volatile,
keep last 5) and reads encircle's republished pose and its commands with ROS 2's default
QoS (reliable, volatile, keep last 10); its stop message, also with the default QoS,
ends the node, whose last command is zero. The domain comes from ``ROS_DOMAIN_ID``.
"""

import json
import os
import random
import subprocess
import sys

import pytest

from _programs import in_ci, require_module, require_program

require_module("cyclonedds", "the ROS 2 runtime speaks DDS through it")

PROBE = r"""
import json, os, subprocess, sys, time
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
import numpy as np
import encircle
from encircle.ros import messages as msg

assert "CYCLONEDDS_URI" not in os.environ
sc = encircle.load_scenario("tunnel")
names = [f"pursuer_{i}" for i in range(sc.pursuers.size)] + ["evader_0"]
node = subprocess.Popen(
    [sys.executable, "-m", "encircle.ros", "node", "tunnel", "--robot", "pursuer_0", "--clock", "wall"],
    stderr=subprocess.PIPE, text=True,
)
dp = DomainParticipant(int(os.environ["ROS_DOMAIN_ID"]))
sensor_data = Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(5))
default = Qos(Policy.Reliability.Reliable(10**8), Policy.Durability.Volatile, Policy.History.KeepLast(10))
def writer(name, kind, qos):
    return DataWriter(dp, Topic(dp, name, kind), qos=qos)
def reader(name, kind):
    return DataReader(dp, Topic(dp, name, kind), qos=default)
mocap = writer(msg.mocap_topic("pursuer_0"), msg.PoseStamped, sensor_data)
team = [writer(msg.pose_topic(n), msg.PoseStamped, sensor_data) for n in names[1:]]
poses, cmds = reader(msg.pose_topic("pursuer_0"), msg.PoseStamped), reader(msg.cmd_topic("pursuer_0"), msg.Twist)
X = np.vstack([sc.pursuers.positions, sc.evader.positions]) + 0.05
heard = {"poses": 0, "commands": 0, "moving": 0}
last = None
deadline = time.monotonic() + 120
while time.monotonic() < deadline and (heard["poses"] < 40 or heard["commands"] < 40):
    now = time.time()
    mocap.write(msg.pose_stamped(X[0, 0], X[0, 1], now))
    for w, p in zip(team, X[1:]):
        w.write(msg.pose_stamped(p[0], p[1], now))
    time.sleep(0.05)
    heard["poses"] += len([p for p in poses.take(100) if isinstance(p, msg.PoseStamped)])
    got = [c for c in cmds.take(100) if isinstance(c, msg.Twist)]
    heard["commands"] += len(got)
    heard["moving"] += sum(c.linear.x != 0 or c.linear.y != 0 for c in got)
stop = writer(msg.STATUS_TOPIC, msg.String, default)
deadline = time.monotonic() + 20
while node.poll() is None and time.monotonic() < deadline:
    stop.write(msg.String("done stopped 0"))  # until the node has matched and heard it
    time.sleep(0.2)
    got = [c for c in cmds.take(100) if isinstance(c, msg.Twist)]
    last = got[-1] if got else last
node.wait(timeout=10)
time.sleep(0.3)
got = [c for c in cmds.take(100) if isinstance(c, msg.Twist)]
last = got[-1] if got else last
heard["exit"] = node.returncode
heard["last"] = None if last is None else [last.linear.x, last.linear.y, last.angular.z]
heard["log"] = node.stderr.read()[-2000:]
print(json.dumps(heard))
"""


def test_a_stock_participant_hears_encircle_and_is_heard(tmp_path):
    unshare = require_program("unshare", "runs the default-configuration test in a loopback-only network namespace")
    require_program("ip", "brings the namespace's loopback interface up")
    if subprocess.run([unshare, "-n", "true"], capture_output=True).returncode != 0:
        message = "needs a network namespace (unshare -n): run as root or allow user namespaces"
        if in_ci():
            pytest.fail(message, pytrace=False)
        pytest.skip(message)
    probe = tmp_path / "probe.py"
    probe.write_text(PROBE)
    env = {k: v for k, v in os.environ.items() if k != "CYCLONEDDS_URI"}
    env["ROS_DOMAIN_ID"] = str(random.randrange(100, 233))
    script = f'ip link set lo up && exec "{sys.executable}" "{probe}"'
    out = subprocess.run(
        [unshare, "-n", "sh", "-c", script], env=env, capture_output=True, text=True, timeout=240, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr[-3000:]
    heard = json.loads(out.stdout.strip().splitlines()[-1])
    assert heard["poses"] >= 40, heard  # encircle's republished pose, read with the default QoS
    assert heard["commands"] >= 40 and heard["moving"] > 0, heard  # its cmd_vel, from sensor-data poses
    assert heard["exit"] == 0 and heard["last"] == [0.0, 0.0, 0.0], heard  # the stock stop message
    assert "stopping: done stopped 0" in heard["log"]
