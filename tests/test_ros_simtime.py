"""Sim time: a node with use_sim_time follows /clock, for now() and for its timers."""

from __future__ import annotations

import itertools

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from vines_msgs_py import topics
from vines_ros.qos import qos

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("ros", ["single", "events"], indirect=True)
def test_node_with_use_sim_time_follows_clock(ros):
    source = ros.add(Node("clock_source", context=ros.context))
    follower = ros.add(
        Node(
            "follower",
            context=ros.context,
            parameter_overrides=[Parameter("use_sim_time", value=True)],
        )
    )
    clock_pub = source.create_publisher(
        topics.CLOCK.msg_class(), topics.CLOCK.name, qos(topics.CLOCK)
    )
    ticks = []
    follower.create_timer(0.1, lambda: ticks.append(follower.get_clock().now().nanoseconds))
    assert ros.spin_until(lambda: clock_pub.get_subscription_count() > 0, 10.0)
    assert follower.get_clock().now().nanoseconds == 0  # no /clock yet: time 0

    # 2 s of sim time in 1 ms steps, as fast as the executor delivers them
    seen = []
    for n in range(1, 2001):
        t = 1.0 + n * 1e-3
        clock_pub.publish(topics.encode_clock(t))
        want = round(t * 1e9)
        ros.spin_until(lambda want=want: follower.get_clock().now().nanoseconds >= want, 5.0)
        seen.append(follower.get_clock().now().nanoseconds == want)
    assert all(seen)
    # a 0.1 s timer on sim time fires once per 0.1 s of /clock, however fast that runs
    assert 18 <= len(ticks) <= 21, ticks
    assert all(b - a >= 0.1e9 - 1e6 for a, b in itertools.pairwise(ticks))
