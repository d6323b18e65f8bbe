"""The one spin loop of every node and tool (suspension_common.ros.spin.spin_until_done).

It serves callbacks until its future is done, a node shuts the context down, or the
timeout passes; whichever comes first ends it, and the result says whether the future is done.
"""
import pytest
import rclpy
from rclpy.task import Future

from ros_fixtures import make_executor, ros_context
from suspension_common.ros.spin import spin_until_done

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]   # bounds a hang only


def _ticking(context, on_tick=None):
    node = rclpy.create_node("spin_probe", context=context)
    ticks = []

    def tick():
        ticks.append(len(ticks))
        if on_tick is not None:
            on_tick(len(ticks))

    node.create_timer(0.01, tick)
    return make_executor(context, node), ticks


def test_ends_when_a_callback_completes_the_future():
    with ros_context() as context:
        done = Future()
        executor, ticks = _ticking(context, lambda n: n == 5 and done.set_result("fifth tick"))
        assert spin_until_done(executor, done)
        assert done.result() == "fifth tick" and len(ticks) >= 5


def test_ends_when_a_node_shuts_the_context_down():
    with ros_context() as context:
        executor, _ = _ticking(context, lambda n: n == 3 and context.try_shutdown())
        assert not spin_until_done(executor, Future())
        assert not context.ok()


def test_gives_up_at_the_timeout_and_serves_callbacks_meanwhile():
    with ros_context() as context:
        executor, ticks = _ticking(context)
        assert not spin_until_done(executor, Future(), timeout_s=0.5)
        assert ticks and context.ok()
