"""The controller node: SuspensionState in, one DamperCommand per state out.

One generic node serves every law; its ``strategy`` parameter selects the law and may
be changed while running (takes effect at the next state, logged, visible in the
``controller`` field of the commands). The per-law executables (``feb_controller``, ...)
are the same node with another default strategy. Every law parameter (the union over all
laws, see :mod:`suspension_ctrl.registry`) and every plausible measurement range
(``sensor_range.<field>.min/max``) is declared, each with a descriptor; an invalid value
(also an inconsistent pair, e.g. a range's min >= max) is refused with the reason and the
old value stays.

The law's filters are designed for a fixed sample time, taken from the parameter
``control_period_s`` (not from consecutive ``t_s``, which would make the filter design
depend on message timing); a warning is logged once if the states arrive at another period.
A state whose seq does not increase (simulator reset) restarts the law's estimators.

One state source: the node follows the publisher (DDS GID) of the first state it receives
and answers only its states; the states of any other publisher (a replay of an old bag, a
second simulator) are counted and reported once per GRAPH_CHECK_PERIOD_S, one line per
publisher, and never restart the estimators. When the followed publisher has left the
graph, the next state's publisher is followed (a new run). It answers the newest state:
each state's callback drains the queue (a deep one, so that a foreign stream cannot push
the live state out) and answers only the newest state of the followed publisher; the
states a newer one overtook (realtime on a loaded machine) are skipped, counted, and logged
per run (at the followed simulator's end status, at a new run and at shutdown).

No object per state: the node takes each state's CDR bytes, reads the fields it needs
from them, calls the law's compiled step (:meth:`~suspension_ctrl.failsafe.Controller.answer`,
the call offline runs make too) and publishes the command's CDR bytes, with the state's
header bytes copied (:mod:`suspension_common.ros.loop_wire`; rclpy's conversion of message
objects cost most of the node's time per state).
"""
from __future__ import annotations

import math
from operator import itemgetter

from rclpy.node import Node
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from suspension_common.params import ParamSpec
from suspension_common.ros.answer_publisher import AnswerPublisher
from suspension_common.ros.graph import describe_publisher, gid_bytes, publisher_nodes, with_message_info
from suspension_common.ros.loop_wire import STATE_FLOAT_FIELDS, STATE_FLOATS_AT, CommandWriter, read_state
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC
from suspension_common.ros.qos import HISTORY_QOS, STATUS_QOS
from suspension_common.ros.parameters import declare_specs, validating_callback
from suspension_common.ros.spin import run_node

from ..measurements import MODE_FAILSAFE, Measurements, signal_fields
from ..registry import NODE_SPECS, check_params, controller_specs, make_controller

#: Relative deviation of the observed state period from control_period_s that is warned about.
PERIOD_TOLERANCE = 0.01
#: Wall time between graph checks of the state topic (a graph query: never per state) and
#: reports of ignored states: the rate limit of those lines.
GRAPH_CHECK_PERIOD_S = 2.0
#: SimStatus states that end a run (the skip count of the run is logged then).
_RUN_ENDS = {SimStatus.STATE_FINISHED: "FINISHED", SimStatus.STATE_ABORTED: "ABORTED",
             SimStatus.STATE_FAULT: "FAULT"}
#: Measurements' signals (after dt_s) from what loop_wire.read_state gives, by whether the law reads the true motion.
_READ_SIGNALS = {true_motion: itemgetter(*(STATE_FLOATS_AT + STATE_FLOAT_FIELDS.index(f)
                                           for f in signal_fields(true_motion)))
                 for true_motion in (False, True)}
_READ_HEAD = itemgetter(0, 1, 2)


def node_specs(default_strategy: str) -> tuple[ParamSpec, ...]:
    """Every parameter the controller node declares, with ``default_strategy`` as the strategy's default.

    Parameters
    ----------
    default_strategy : str
        One of the registry's laws.

    Returns
    -------
    tuple of ParamSpec
        ``strategy``, ``control_period_s``, then every law parameter and measurement range.
    """
    strategy, period = NODE_SPECS
    return (ParamSpec(strategy.name, default_strategy, strategy.description, choices=strategy.choices),
            period) + controller_specs()


class ControllerNode(Node):
    """One DamperCommand per SuspensionState, by the law the ``strategy`` parameter selects (see the module).

    Its ROS parameters are :func:`node_specs`; each may be changed while running (an invalid
    value or pair is refused and the old value stays).

    Parameters
    ----------
    strategy : str, optional
        Default of the ``strategy`` parameter.
    node_name : str, optional
        ROS node name.
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``parameter_overrides``, ``context``).

    Raises
    ------
    ParameterError
        If a parameter (or a law's cross-check of them) is refused at start-up.
    """

    def __init__(self, strategy: str = "passive", node_name: str = "controller", **kwargs):
        super().__init__(node_name, **kwargs)
        self._specs = node_specs(strategy)
        self._values = declare_specs(self, self._specs)
        self._set_period(self._values["control_period_s"])
        check_params(self._controller_values(self._values), self._dt_s)  # a bad preset fails at start, for any law
        self._controller = self._build(self._values)
        self.add_on_set_parameters_callback(validating_callback(self._specs, self._on_change))
        self._writer = CommandWriter(self._controller.strategy)
        self._last_seq = -1
        self._last_t_s = math.nan
        self._failsafe_logged = False
        self._period_warned = False
        # a run's first answer waits until the command path is matched (the writer would drop it)
        self._answers = AnswerPublisher(self, DamperCommand, COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC, HISTORY_QOS,
                                       raw=True)
        self._source: bytes | None = None             # GID of the state publisher followed
        self._source_on_graph = False                  # seen on the graph since followed
        self._new_source = False                       # followed since the last answer, after another
        self._ignored: dict[bytes, int] = {}           # states of other publishers since the last report
        self._answered = self._skipped = self._longest_skip = 0   # this run's states of the source
        self._subscription = self.create_subscription(SuspensionState, STATE_TOPIC, with_message_info(self._on_state),
                                                      HISTORY_QOS, raw=True)
        self.create_subscription(SimStatus, STATUS_TOPIC, with_message_info(self._on_status), STATUS_QOS)
        self._state_publishers = 1
        self.create_timer(GRAPH_CHECK_PERIOD_S, self._check_state_publishers)
        self.get_logger().info(f"controller '{self._controller.strategy}' at {self._dt_s} s control period")

    @staticmethod
    def _controller_values(values: dict) -> dict:
        return {s.name: values[s.name] for s in controller_specs()}

    @classmethod
    def _build(cls, values: dict, previous=None):
        return make_controller(values["strategy"], cls._controller_values(values), values["control_period_s"], previous)

    def _on_change(self, changed: dict) -> None:
        values = {**self._values, **changed}
        old = self._controller
        # ParameterError from either call -> the set is refused and the old values stay
        check_params(self._controller_values(values), values["control_period_s"],
                     None if "control_period_s" in changed else set(changed))
        new = self._build(values, old)
        self._controller, self._values = new, values
        self._set_period(values["control_period_s"])
        if new.strategy != old.strategy:
            self._writer = CommandWriter(new.strategy)
        if new.strategy != old.strategy:
            self.get_logger().info(f"strategy switched: {old.strategy} -> {new.strategy} (from the next state)")
        else:
            self.get_logger().info(f"parameters changed: {', '.join(f'{k}={v}' for k, v in changed.items())}")

    def _check_state_publishers(self) -> None:
        """Slow timer: the followed publisher still on the graph, other publishers, ignored states."""
        publishers = publisher_nodes(self, STATE_TOPIC)
        log, source = self.get_logger(), self._source
        if source is not None and source in publishers:
            self._source_on_graph = True
        elif source is not None and self._source_on_graph:   # (discovery may list it after its first state)
            log.warning(f"the state publisher this controller followed ({describe_publisher(self, STATE_TOPIC, source)}"
                        ") has left the graph: it follows the next publisher whose state arrives")
            self._source = None
        n = len(publishers)
        if n > 1 and n != self._state_publishers:
            followed = describe_publisher(self, STATE_TOPIC, self._source) if self._source else "the first to publish"
            log.warning(f"{n} publishers on {STATE_TOPIC} (a second simulator or a replay?): this controller "
                        f"answers only {followed}")
        self._state_publishers = n
        ignored, self._ignored = self._ignored, {}
        for gid, count in ignored.items():
            log.warning(f"ignored {count} state(s) from {describe_publisher(self, STATE_TOPIC, gid)}: this controller "
                        f"follows {describe_publisher(self, STATE_TOPIC, self._source) if self._source else 'none'}")

    def _follow(self, gid: bytes) -> None:
        """Follow the states of publisher ``gid`` from now on (a new run)."""
        self._source, self._source_on_graph = gid, False
        self._new_source = self._last_seq >= 0      # (at the very first state the law is fresh)
        self.get_logger().info(f"following the states of {describe_publisher(self, STATE_TOPIC, gid)}")

    def _report_answers(self, end: str) -> None:
        """Log how many states of the run were answered and skipped, once (nothing before the first state)."""
        if self._answered:
            self.get_logger().info(
                f"{end}: answered {self._answered} states, skipped {self._skipped} (a newer state had arrived "
                f"before they were read; longest run of skipped states {self._longest_skip})")
        self._answered = self._skipped = self._longest_skip = 0

    def _on_status(self, status: SimStatus, message_info: dict) -> None:
        """A run end of the simulator whose states this controller follows: log the run's answered states."""
        end = _RUN_ENDS.get(status.state)
        if end is None or not self._answered or self._source is None:
            return
        # graph queries, at a run's end only: is this status from the node publishing the followed states?
        node = publisher_nodes(self, STATUS_TOPIC).get(gid_bytes(message_info["publisher_gid"]))
        if node is not None and node == publisher_nodes(self, STATE_TOPIC).get(self._source):
            self._report_answers(f"run {status.run_id} of {node} ended ({end})")

    def on_shutdown(self, reason: str = "shutdown") -> None:
        """Log the current run's answered and skipped states (run_node calls this at exit)."""
        self._report_answers(f"at {reason}")

    def _set_period(self, dt_s: float) -> None:
        self._dt_s = dt_s
        self._period_tolerance_s = PERIOD_TOLERANCE * dt_s

    def _take_state(self) -> tuple[bytes, dict] | None:
        """The next queued state's CDR bytes and its message info (None: the queue is empty; about 1 us)."""
        return self._subscription.handle.take_message(SuspensionState, True)

    def _from_source(self, state: bytes, message_info: dict) -> bytes | None:
        """``state`` if the followed publisher sent it (the first to publish is followed), else None (counted)."""
        gid = gid_bytes(message_info["publisher_gid"])
        if gid == self._source:
            return state
        if self._source is not None:
            self._ignored[gid] = self._ignored.get(gid, 0) + 1
            return None
        self._follow(gid)
        return state

    def _on_state(self, state: bytes, message_info: dict) -> None:
        """Answer the newest queued state of the followed publisher (the older ones are skipped)."""
        newest = self._from_source(state, message_info)
        for queued in iter(self._take_state, None):
            newer = self._from_source(*queued)
            if newer is not None:
                newest = newer
        if newest is not None:
            self._answer(newest)

    def _answer(self, state: bytes) -> None:
        fields = read_state(state)
        head, seq, t_s = _READ_HEAD(fields)
        controller = self._controller
        new_source, self._new_source = self._new_source, False
        if new_source or seq <= self._last_seq:
            self._report_answers("the previous run")
            self.get_logger().info(f"new run (state seq {seq}{' of a new publisher' if new_source else ' went back'}"
                                   "): estimators restarted")
            controller = self._controller = self._build(self._values)
            self._answers.new_run()    # maybe another simulator: its reader may be new
        elif seq > self._last_seq + 1 >= 1:    # a newer state replaced these before they were read
            gap = seq - self._last_seq - 1
            self._skipped += gap
            self._longest_skip = max(self._longest_skip, gap)
        elif (not self._period_warned
              and abs(t_s - self._last_t_s - self._dt_s) > self._period_tolerance_s):
            self._period_warned = True
            self.get_logger().warning(f"states arrive every {t_s - self._last_t_s} s but control_period_s = "
                                      f"{self._dt_s} s; set control_period_s to the simulator's control period")
        self._last_seq, self._last_t_s = seq, t_s
        self._answered += 1
        # Measurements.from_state's signals, the ControlOutput fields back (Controller.step without its objects)
        signals = _READ_SIGNALS[controller.true_motion](fields)
        current_a, mode, frequency_hz, v_s, switching = controller.answer(self._dt_s, *signals)
        command = self._writer.serialize(head, seq, current_a, mode, frequency_hz, v_s, switching,
                                         controller.invalid_input_count)
        self._answers.publish(command)
        if mode == MODE_FAILSAFE and not self._failsafe_logged:
            self._failsafe_logged = True
            self.get_logger().warning(
                f"invalid measurements at seq {seq} ({controller.implausible(Measurements(self._dt_s, *signals))}): "
                f"fail-safe current {current_a} A; further invalid samples are only counted "
                "(invalid_input_count in the commands)")


def main(args=None, strategy: str = "passive") -> int:
    """Generic ``controller`` executable (default strategy passive).

    Parameters
    ----------
    args : list of str, optional
        Command line with ROS arguments (``--ros-args -p strategy:=feb``); None: ``sys.argv``.
    strategy : str, optional
        Default of the ``strategy`` parameter.

    Returns
    -------
    int
        0 after SIGINT/SIGTERM; 2 for a parameter or law set-up refused at start-up, 130 for Ctrl-C
        during start-up (:func:`~suspension_common.ros.spin.run_node`).
    """
    return run_node(lambda: ControllerNode(strategy), args)


def _law_main(strategy: str):
    def law_main(args=None) -> int:
        return main(args, strategy)

    law_main.__doc__ = f"``{strategy}_controller`` executable: the controller node with strategy {strategy}."
    return law_main


passive_main = _law_main("passive")
mix1_main = _law_main("mix1")
feb_main = _law_main("feb")
skyhook_main = _law_main("skyhook")
groundhook_main = _law_main("groundhook")
add_main = _law_main("add")
sh_add_main = _law_main("sh_add")
continuous_skyhook_main = _law_main("continuous_skyhook")
continuous_groundhook_main = _law_main("continuous_groundhook")
hybrid_main = _law_main("hybrid")
clipped_lqr_main = _law_main("clipped_lqr")
pdd_main = _law_main("pdd")
