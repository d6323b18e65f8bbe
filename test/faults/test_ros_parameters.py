"""Start-up parameters at the ROS layer: an integer where a double is declared is taken,
and a name no node declares is named with the closest known ones (not silently ignored).
"""
import rclpy
import pytest
from rclpy.context import Context
from rclpy.parameter import Parameter

from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_sim.nodes.recorder_node import RecorderNode
from suspension_sim.nodes.simulator_node import SimulatorNode
from suspension_common.ros.parameters import unknown_overrides_warning


@pytest.mark.parametrize("cls, given, double, typo, meant", [
    (SimulatorNode, [], "real_time_factor", "mdoe", "mode"),
    (ControllerNode, [], "mix1.alpha_radps", "stratgy", "strategy"),
    (RecorderNode, ["output:={tmp}/bag"], "flush_period_s", "ouptut", "output"),
])
def test_integer_for_double_and_misspelled_names(cls, given, double, typo, meant, tmp_path):
    args = ["--ros-args"]
    for p in [*given, f"{double}:=10", f"{typo}:=x"]:
        args += ["-p", p.format(tmp=tmp_path)]
    context = Context()
    rclpy.init(context=context, args=args)
    try:
        node = cls(context=context)
        value = node.get_parameter(double).value
        assert value == 10.0 and isinstance(value, float)
        warning = unknown_overrides_warning(node)
        assert warning is not None and f"'{typo}' (did you mean '{meant}'" in warning
        hook = getattr(node, "on_shutdown", None)
        if hook is not None:
            hook()
        node.destroy_node()
    finally:
        context.try_shutdown()


def test_integer_for_double_while_running_is_refused_and_the_value_kept():
    # declare_specs converts start-up values only; rclpy refuses a set of another type
    # before any callback sees it, so the old value stays (suspension_common/ros/parameters.py).
    context = Context()
    rclpy.init(context=context, args=["--ros-args", "-p", "mix1.alpha_radps:=10"])
    try:
        node = ControllerNode(context=context)
        (result,) = node.set_parameters([Parameter("mix1.alpha_radps", value=20)])
        assert not result.successful and "Wrong parameter type" in result.reason
        assert node.get_parameter("mix1.alpha_radps").value == 10.0
        (result,) = node.set_parameters([Parameter("mix1.alpha_radps", value=20.0)])
        assert result.successful and node.get_parameter("mix1.alpha_radps").value == 20.0
        node.destroy_node()
    finally:
        context.try_shutdown()


def test_no_warning_when_every_name_is_known():
    context = Context()
    rclpy.init(context=context, args=["--ros-args", "-p", "mode:=free", "-p", "duration_s:=2"])
    try:
        node = SimulatorNode(context=context)
        assert unknown_overrides_warning(node) is None
        node.on_shutdown()
        node.destroy_node()
    finally:
        context.try_shutdown()
