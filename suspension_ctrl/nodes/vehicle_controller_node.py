"""The vehicle controller node: VehicleState in, one VehicleCommand (four currents) per state out.

It runs :func:`suspension_ctrl.vehicle.make_vehicle_controller`'s controller, bound to the
signals it reads (:attr:`VehicleController.signals`, vehicle sample names such as
``fl_a_s_mps2``, ``a_y_mps2``), each read from the VehicleState field that holds it (a body
field by name, a corner field ``<c>_<f>`` as element c of the array ``f``): the compiled
vehicle law (:func:`~suspension_ctrl.law_kernels.vehicle_controller_step`) reads them by
column straight from the state's CDR float block, and the command is written as CDR bytes. ``strategy`` and
every vehicle controller parameter (:func:`vehicle_controller_specs`) may be changed while
running: the controller is rebuilt and answers from the next state (logged, visible in
the ``controller`` field of the commands). A state whose seq does not increase (simulator
reset) restarts the controller's estimators. A run's first answer waits until the command
path is matched (:class:`~suspension_common.ros.answer_publisher.AnswerPublisher`).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from rclpy.node import Node
from suspension_msgs.msg import VehicleCommand, VehicleState

from suspension_common.ros.answer_publisher import AnswerPublisher
from suspension_common.ros.parameters import declare_specs, validating_callback
from suspension_common.ros.qos import HISTORY_QOS
from suspension_common.ros.spin import run_node
from suspension_common.ros.vehicle_wire import CommandWriter, check_layout, float_index, read_state
from suspension_common.topics import VEHICLE_COMMAND_TOPIC, VEHICLE_STATE_TOPIC, VEHICLE_STATUS_TOPIC

from ..vehicle import CORNERS, VehicleController, make_vehicle_controller, vehicle_controller_specs

#: Corner fields whose VehicleState array has another name (the body block has a field of the same name).
_CORNER_ARRAY_NAMES = {f"{c}_{f}": f"{c}_wheel_{f}" for c in CORNERS for f in ("x_m", "speed_mps")}


def state_columns(signals: Sequence[str]) -> np.ndarray:
    """Each signal's index in a serialised VehicleState's float block (:func:`read_state`): the law's ``columns``.

    ``signals`` are vehicle sample names (a body field such as ``a_y_mps2``, or ``<corner>_<field>``).

    Examples
    --------
    >>> from rclpy.serialization import serialize_message
    >>> msg = VehicleState(seq=7, a_y_mps2=2.5)
    >>> msg.z_def_m[3], msg.wheel_x_m[0] = -0.01, 3.0
    >>> _, seq, _, floats = read_state(serialize_message(msg))
    >>> seq, floats[state_columns(["rr_z_def_m", "a_y_mps2", "fl_x_m"])].tolist()
    (7, [-0.01, 2.5, 3.0])
    """
    return np.array([float_index(_CORNER_ARRAY_NAMES.get(name, name)) for name in signals], dtype=np.int64)


class VehicleControllerNode(Node):
    """One VehicleCommand per VehicleState by the ``strategy`` parameter's vehicle controller (see the module)."""

    def __init__(self, strategy: str = "passive", node_name: str = "vehicle_controller", **kwargs):
        super().__init__(node_name, **kwargs)
        self._specs = tuple(s.with_default(strategy) if s.name == "strategy" else s
                            for s in vehicle_controller_specs())
        self._values = declare_specs(self, self._specs)
        self._build(self._values)
        self.add_on_set_parameters_callback(validating_callback(self._specs, self._on_change))
        self._writer = CommandWriter(self._controller.name)
        self._last_seq = -1
        self._answers = AnswerPublisher(self, VehicleCommand, VEHICLE_COMMAND_TOPIC, VEHICLE_STATE_TOPIC,
                                       VEHICLE_STATUS_TOPIC, HISTORY_QOS, raw=True)
        check_layout()       # the states are read from their CDR bytes
        self.create_subscription(VehicleState, VEHICLE_STATE_TOPIC, self._on_state, HISTORY_QOS, raw=True)
        self.get_logger().info(f"vehicle controller '{self._controller.name}' at "
                               f"{self._values['control_period_s']} s control period")

    def _build(self, values: dict) -> None:
        """Make the controller ``values`` describe (ParameterError: refused, the old one stays) and bind it."""
        params = {k: v for k, v in values.items() if k not in ("strategy", "control_period_s")}
        controller: VehicleController = make_vehicle_controller(values["strategy"], params,
                                                                values["control_period_s"])
        self._step = controller.bind_columns(state_columns(controller.signals))
        self._controller = controller

    def _on_change(self, changed: dict) -> None:
        values = {**self._values, **changed}
        old = self._controller.name
        self._build(values)
        self._values = values
        new = self._controller.name
        self.get_logger().info(f"strategy switched: {old} -> {new} (from the next state)" if new != old else
                               f"parameters changed: {', '.join(f'{k}={v}' for k, v in changed.items())}")

    @property
    def controller(self) -> VehicleController:
        """The controller answering the states now."""
        return self._controller

    def _on_state(self, data: bytes) -> None:
        head, seq, _, floats = read_state(data)
        if seq <= self._last_seq:
            self.get_logger().info(f"new run (state seq {seq} went back): estimators restarted")
            self._build(self._values)
            self._answers.new_run()
        self._last_seq = seq
        currents = self._step(floats)
        if self._writer.controller != self._controller.name:
            self._writer = CommandWriter(self._controller.name)
        # Python numbers: struct packs numpy scalars 3 us slower (a fifth of this callback)
        self._answers.publish(self._writer.serialize(head, seq, currents.tolist(),
                                                     self._controller.last_modes.tolist()))


def main(args=None) -> int:
    """``vehicle_controller`` executable: exit status 0, or 2 for a parameter it refuses at start-up."""
    return run_node(VehicleControllerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
