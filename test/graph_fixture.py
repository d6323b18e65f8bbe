"""The ``graph`` fixture of the simulator node tests, a pytest plugin.

A module requests it with ``pytest_plugins = ["graph_fixture"]`` instead of importing it
(a test parameter would shadow the import). Nothing imports this module directly, so pytest
can rewrite its asserts.
"""
import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from suspension_msgs.msg import SimStatus, SuspensionState

from ros_helpers import Collector
from suspension_common.ros.qos import HISTORY_QOS, STATUS_QOS
from suspension_common.topics import STATE_TOPIC, STATUS_TOPIC


@pytest.fixture
def graph():
    """An executor plus a probe node collecting states and status; everything is torn down after.

    On the default context: the test module initialises it (test_simulator_node's ``ros``).
    """
    executor = EventsExecutor()
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    probe = add(rclpy.create_node("probe"))
    states = Collector(probe, SuspensionState, STATE_TOPIC, HISTORY_QOS)
    statuses = Collector(probe, SimStatus, STATUS_TOPIC, STATUS_QOS)
    yield executor, add, probe, states, statuses
    for node in nodes:
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()   # releases the nodes' handles: their endpoints leave the graph
