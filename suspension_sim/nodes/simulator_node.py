"""ROS 2 simulator node: the plant in the loop.

It owns one core :class:`~suspension_sim.simulation.Simulation` (the very object the
offline runner steps) and a :class:`~suspension_sim.supervisor.Supervisor` (command
validation, the fail-safe watchdog, the held command: pure Python on an injected clock),
and only wires them to topics, parameters, timers and, in realtime mode, a
:class:`~suspension_sim.stepping.SteppingThread`: publish state k, take the DamperCommand
answering it, ``advance``, repeat.

Modes (``mode``, changeable while running): ``lockstep`` steps when the answer to the
newest state arrives (bit-identical to the offline runner); ``realtime`` releases steps on
absolute wall-clock deadlines at ``real_time_factor``, holding the latest command, its
clock started by the first command; ``free`` steps as fast as possible between command
reads.

A plant with a passive damper (linear, valved) follows no current: the run says so in a
warning at its start and in its summary, and still checks, clamps and counts every
command as for the MR damper, so any controller can drive it.

Threads (realtime): the stepping thread only steps, publishes the state (and /clock,
stress) and asks the supervisor for the held current; the executor thread takes the
commands, publishes the periodic status and does every change of the run (reset, mode
change, the end of the run, shutdown), each after stopping and joining the stepping
thread. Statuses go out from either thread under one lock.

The behaviour on a shared graph (the publisher lock, a second simulator), the fail-safe,
the realtime timing and how runs end (FINISHED, FAULT, ABORTED) are described in
docs/ros_graph.md.
"""
from __future__ import annotations

import math
import threading
import time
from typing import Any, Callable

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.subscription import Subscription
from rclpy.timer import Timer
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from suspension_msgs.msg import ComponentStress, DamperCommand, SimStatus, SuspensionState

from suspension_common.params import ParameterError, ParamSpec
from suspension_common.ros.fields import field_reader
from suspension_sim.ros.convert import fill_state, fill_timing, stamp
from suspension_common.ros.graph import describe_publisher, gid_bytes, gid_text, publisher_nodes, with_message_info
from suspension_common.ros.qos import CLOCK_QOS, HISTORY_QOS, SERVICE_QOS, STATUS_QOS
from suspension_common.topics import CLOCK_TOPIC, COMMAND_TOPIC, RESET_SERVICE, STATE_TOPIC, STATUS_TOPIC, STRESS_TOPIC
from suspension_common.ros.parameters import declare_specs, descriptor, validating_callback
from suspension_common.ros.spin import run_node
from suspension_sim.plant.dampers import passive_note
from suspension_sim.plant.kernel import OUT_FIELDS
from suspension_sim.scenario import SCENARIO_PARAMETERS, load_scenario
from suspension_sim.simulation import Simulation
from suspension_sim.plant_factory import build_simulation
from suspension_sim.stepping import Schedule, SteppingThread, check_os_scheduling, hold_fifo_priority
from suspension_sim.supervisor import MODES, Command, Supervisor, Verdict
from suspension_sim.timing import TimingStats

NODE_PARAMETERS = [
    ParamSpec("mode", "lockstep",
              "Loop mode: lockstep (deterministic), realtime (wall clock) or free (as fast as possible)",
              choices=MODES),
    ParamSpec("real_time_factor", 1.0, "Realtime mode: simulated seconds per wall second (a change while running "
              "re-anchors the schedule at the current step)", min=0.01, max=100.0),
    ParamSpec("command_timeout_s", 1.0, "Wall time without a valid command before the fail-safe current is applied",
              min=1e-4, max=60.0, unit="s"),
    ParamSpec("failsafe_wait_s", 0.002, "Lockstep, fail-safe active: wall time each step still waits for a command",
              min=0.0, max=10.0, unit="s"),
    ParamSpec("failsafe_current_a", 0.0, "Damper current applied while commands are missing or invalid",
              min=0.0, max=2.5, unit="A"),
    ParamSpec("wait_for_subscribers", 1, "Start only when this many nodes subscribe to the state topic and a command "
              "publisher is matched (0: at once)",
              min=0, max=64),
    ParamSpec("publish_clock", True, "Publish /clock with the simulation time"),
    ParamSpec("status_period_s", 0.1, "Wall time between periodic status messages while a run is going (a status "
              "also goes out at every start and finish, and when the fail-safe engages or is released)",
              min=0.001, max=3600.0, unit="s"),
    ParamSpec("free_batch_steps", 50, "Free mode: steps per executor turn (commands are read between turns)",
              min=1, max=100000),
    ParamSpec("shutdown_on_finish", False, "Shut the node down once the scenario has finished (or faulted)"),
    ParamSpec("allow_shared_graph", False, "Start a run although other nodes publish on the state topic (another "
              "simulator, a replay): their states would mix with this run's"),
    ParamSpec("realtime_priority", 0, "Realtime mode: SCHED_FIFO priority of the stepping thread, the executor "
              "thread one below while it runs (0: the normal scheduler; needs CAP_SYS_NICE or an rtprio limit, else "
              "a warning and normal priority)",
              min=0, max=99),
    ParamSpec("realtime_cpu", -1, "Realtime mode: the CPU the stepping thread is pinned to (-1: any; a CPU "
              "the process may not use is refused)", min=-1, max=4095),
]

#: Wall time the graph must stay matched before a run starts: this node's own discovery of the
#: other side, with a margin for the others' (the controller's command writer and a recorder's
#: reader: the controller waits for that match itself, SimStatus.command_readers; 1.0 s since a
#: clean-clone launch test at 0.25 s recorded none of 500 commands, before that wait existed).
STARTUP_SETTLE_S = 1.0
#: shutdown_on_finish: longest wait for subscribers to acknowledge the last samples.
SHUTDOWN_ACK_TIMEOUT_S = 5.0
#: Shutdown (signal): longest wait for subscribers to acknowledge the ABORTED status.
ABORT_ACK_TIMEOUT_S = 1.0
#: Wall time between graph checks (other state publishers, the locked controller) and
#: reports of rejected commands: the rate limit of those warnings.
GRAPH_CHECK_PERIOD_S = 1.0
#: Fail-safe active, foreign commands arriving: shortest wall time between checks whether
#: the locked controller has left the graph (so a restarted controller takes over soon).
RELOCK_CHECK_PERIOD_S = 0.1
#: A simulator waiting to start says what it waits for this often.
WAIT_LOG_PERIOD_S = 5.0
#: Realtime: wall time between the executor's checks whether the stepping thread has
#: ended the run (finished, faulted or failed); the steps themselves never wait on it.
STEPPING_WATCH_PERIOD_S = 0.01

#: The status message while other nodes publish states (after the count).
OTHER_PUBLISHERS_MESSAGE = "other publisher(s) on"

IDLE, RUNNING, FINISHED = SimStatus.STATE_IDLE, SimStatus.STATE_RUNNING, SimStatus.STATE_FINISHED
ABORTED, FAULT = SimStatus.STATE_ABORTED, SimStatus.STATE_FAULT
_READ_COMMAND = field_reader(DamperCommand, ("seq", "current_a", "controller"))


def _priority_unchanged() -> None:
    """The executor thread's priority when no stepping thread runs: as it was."""


class SimulatorNode(Node):
    """The plant in the loop (see the module docstring).

    Wires a :class:`Simulation` and a :class:`Supervisor` to the topics, the reset service,
    the parameters and the timers. Its ROS parameters are ``scenario`` (read-only), the
    scenario parameters (:data:`~suspension_sim.scenario.SCENARIO_PARAMETERS`, applied at
    the next reset) and :data:`NODE_PARAMETERS` (applied at once); an invalid value is
    refused and the old value stays.

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``parameter_overrides``, ``context``).

    Raises
    ------
    ParameterError
        If the scenario a parameter names cannot be built, or a scheduling parameter is
        not allowed on this OS, at start-up.
    """

    #: What a simulator of another plant (the vehicle's) changes: node name, messages, topics, sample fields.
    node_name = "simulator"
    state_type, command_type = SuspensionState, DamperCommand
    state_topic, command_topic, status_topic, reset_service = STATE_TOPIC, COMMAND_TOPIC, STATUS_TOPIC, RESET_SERVICE
    field_names = OUT_FIELDS
    raw_commands = False            # True: _read_command gets each command's CDR bytes

    def __init__(self, **kwargs):
        super().__init__(self.node_name, **kwargs)
        self._scenario_values: dict[str, Any] = self._declare_scenario()
        self._cfg: dict[str, Any] = declare_specs(self, NODE_PARAMETERS)
        self.add_on_set_parameters_callback(validating_callback(NODE_PARAMETERS, self._on_node_change))

        self._os_scheduling: tuple[int, tuple[int, ...]] = self._check_os_scheduling(self._cfg)
        self._sim: Simulation = self._build(self._scenario_values)
        self._timing: TimingStats = TimingStats(self._sim.scenario.control_period_s)
        self._supervisor: Supervisor = Supervisor(
            time.monotonic, command_timeout_s=self._cfg["command_timeout_s"],
            failsafe_wait_s=self._cfg["failsafe_wait_s"], failsafe_current_a=self._cfg["failsafe_current_a"],
            on_failsafe=self._on_failsafe, stats=self._timing)
        self._state_pub: Publisher = self.create_publisher(self.state_type, self.state_topic, HISTORY_QOS)
        self._status_pub: Publisher = self.create_publisher(SimStatus, self.status_topic, STATUS_QOS)
        self._clock_pub: Publisher = self.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
        self._stress_pub: Publisher | None = None
        self._add_stress_publisher()
        self._command_sub: Subscription = self.create_subscription(
            self.command_type, self.command_topic, with_message_info(self._on_command), HISTORY_QOS,
            raw=self.raw_commands)
        self.create_service(Trigger, self.reset_service, self._on_reset, qos_profile=SERVICE_QOS)

        self._state_msg = self.state_type()
        self._stress_msg: ComponentStress = ComponentStress()
        self._clock_msg: Clock = Clock()
        self._clock_wanted: bool = False
        self._status: SimStatus = SimStatus()
        self._status.run_id = 0
        self._status_lock: threading.Lock = threading.Lock()   # status goes out from either thread
        self._failsafe_message: str = ""
        self._run_state: int = IDLE
        self._current_range_a: tuple[float, float] = self._damper_range()
        self._plant_name: str = self._sim.params.name
        self._wall_start: float = time.monotonic()
        self._loop_timer: Timer | None = None
        self._status_timer: Timer | None = None
        self._shutdown_timer: Timer | None = None
        self._stepper: SteppingThread | None = None     # realtime: the thread stepping the run
        self._executor_priority_undo: Callable[[], None] = _priority_unchanged   # while the stepper runs
        self._stepping_end: int = FINISHED                # how the stepping thread ended the run
        self._ready_since: float | None = None
        self._wait_log_at: float = time.monotonic() + WAIT_LOG_PERIOD_S
        self._relock_checked_at: float = -math.inf
        self._start_timer: Timer = self.create_timer(0.05, self._try_start)
        self.create_timer(GRAPH_CHECK_PERIOD_S, self._check_graph)
        self._publish_status()

    # --- the plant (what a simulator of another plant overrides) ------------------------
    def _declare_scenario(self) -> dict[str, Any]:
        """Declare ``scenario`` (read-only) and the scenario parameters it gives defaults; their values."""
        scenario_spec = ParamSpec("scenario", "mr_test1_bump",
                                  "Scenario params file (name under config/scenarios/ or a path) whose values are the "
                                  "defaults of the scenario parameters below")
        self.declare_parameter("scenario", scenario_spec.default, descriptor(scenario_spec, read_only=True))
        base = load_scenario(self.get_parameter("scenario").value).to_params()
        self._scenario_specs = [s.with_default(base[s.name]) if s.name in base else s for s in SCENARIO_PARAMETERS]
        values = declare_specs(self, self._scenario_specs)
        self.add_on_set_parameters_callback(validating_callback(self._scenario_specs, self._on_scenario_change))
        return values

    @staticmethod
    def _build(values: dict[str, Any]) -> Simulation:
        """The simulation the scenario parameters describe (ParameterError if they describe none)."""
        return build_simulation(values)

    @staticmethod
    def _fill_state(msg, values, plant: str) -> bool:
        """Copy the sample into the state message (at least its seq and stamp); False when it is not finite."""
        return fill_state(msg, values, plant)

    def _state_payload(self):
        """What goes out on the state topic: the filled message (or its serialised bytes)."""
        return self._state_msg

    @staticmethod
    def _read_command(msg) -> Command:
        return Command(*_READ_COMMAND(msg))

    def _damper_range(self) -> tuple[float, float]:
        """The current range [A] a command must keep to."""
        return self._sim.params.current_range_a

    def _passive_note(self) -> str:
        """What the run must say when its plant follows no current ('' when it does)."""
        return passive_note(self._sim.params.damper)

    # --- parameters ---------------------------------------------------------------------
    def _on_scenario_change(self, values: dict) -> None:
        """Check scenario parameters now, by building what they describe; they apply at the next reset."""
        self._build({**self._scenario_values, **values})
        self._scenario_values.update(values)
        self.get_logger().info(f"scenario parameters {sorted(values)} changed: they apply at the next reset")

    @staticmethod
    def _check_os_scheduling(cfg: dict[str, Any]) -> tuple[int, tuple[int, ...]]:
        """The stepping thread's (priority, cpus), checked against what this OS allows."""
        cpu = cfg["realtime_cpu"]
        return check_os_scheduling(cfg["realtime_priority"], () if cpu < 0 else (cpu,),
                                   priority_name="realtime_priority", cpus_name="realtime_cpu")

    def _on_node_change(self, values: dict) -> None:
        cfg = {**self._cfg, **values}
        self._os_scheduling = self._check_os_scheduling(cfg)   # a refused CPU refuses the set
        mode_changed = cfg["mode"] != self._cfg["mode"]
        running = self._run_state == RUNNING
        # before the mode changes under the stepping thread
        stepper = self._stop_stepping() if running and mode_changed else None
        self._cfg = cfg
        sup = self._supervisor
        sup.command_timeout_s, sup.failsafe_wait_s = cfg["command_timeout_s"], cfg["failsafe_wait_s"]
        sup.failsafe_current_a = cfg["failsafe_current_a"]
        if not running:
            return
        if stepper is not None and stepper.ended_itself:
            self._conclude_stepping(stepper)   # it ran the last step (or failed) before the executor saw it
            return
        if mode_changed:
            self.get_logger().info(f"mode -> {cfg['mode']}")
            answered = sup.set_mode(cfg["mode"])
            self._arm_loop()
            if answered is not None:       # into lockstep: the newest state's answer came already
                self._step(answered)
        elif "real_time_factor" in values:
            self._set_step_period()
            if self._stepper is not None:
                self._stepper.reanchor(cfg["real_time_factor"])
        if "status_period_s" in values:
            self._arm_status_timer()

    # --- run control --------------------------------------------------------------------
    def _try_start(self) -> None:
        """Start once the subscribers (and, with any, a command publisher) are matched.

        Matching is seen from this side first; STARTUP_SETTLE_S more lets the other side
        match too, so the first state and the first command are not lost to discovery.
        """
        wanted = self._cfg["wait_for_subscribers"]
        subscribers, commanders = self._state_pub.get_subscription_count(), self._command_sub.get_publisher_count()
        waiting_for = [] if wanted == 0 or (subscribers >= wanted and commanders >= 1) else [
            f"{wanted} subscribers of {self.state_topic} (have {subscribers}) and a publisher of {self.command_topic} "
            f"(have {commanders})"]
        occupied = self._graph_occupied()
        if occupied:
            waiting_for.append(occupied)
        now = time.monotonic()
        if waiting_for:
            self._ready_since = None
            if now >= self._wait_log_at:
                self._wait_log_at = now + WAIT_LOG_PERIOD_S
                self.get_logger().info(f"waiting to start: {'; '.join(waiting_for)}")
            return
        if wanted and self._ready_since is None:
            self._ready_since = now
        if wanted and now - self._ready_since < STARTUP_SETTLE_S:
            return
        self._start_timer.cancel()
        self._start()

    def _graph_occupied(self) -> str:
        """Why this graph is not this simulator's alone ('' when it is, or shared graphs are allowed).

        Updates other_state_publishers.
        """
        others = max(0, self.count_publishers(self.state_topic) - 1)
        s = self._status
        if others != s.other_state_publishers:
            s.other_state_publishers = others
            if others:
                nodes = ", ".join(sorted(publisher_nodes(self, self.state_topic).values()))
                s.message = (f"{others} {OTHER_PUBLISHERS_MESSAGE} {self.state_topic} (another simulator or a "
                             f"replay?); the nodes publishing states: {nodes}")
                self.get_logger().warning(s.message)
            elif OTHER_PUBLISHERS_MESSAGE in s.message:
                s.message = ""           # the condition has ended
            self._publish_status()
        if not others or self._cfg["allow_shared_graph"]:
            return ""
        return (f"the graph to itself: {others} other node(s) publish on {self.state_topic} "
                "(set allow_shared_graph:=true to run anyway)")

    def _start(self) -> None:
        self._sim.reset()
        self._current_range_a = self._damper_range()
        self._plant_name = self._sim.params.name
        self._status.message = ""
        # the controller cannot see the readers it has not discovered yet (a recorder's): it waits for this many
        self._status.command_readers = self.count_subscribers(self.command_topic)
        self._timing.reset(self._sim.scenario.control_period_s)
        self._supervisor.start_run(self._cfg["mode"], self._current_range_a, self._sim.step_index)
        self._wall_start = time.monotonic()
        self._run_state = RUNNING
        sc = self._sim.scenario
        self.get_logger().info(f"run {self._status.run_id}: scenario '{sc.name}' on plant '{sc.plant}', "
                               f"{self._cfg['mode']} mode, {sc.duration_s:g} s at dt {sc.control_period_s:g} s")
        passive = self._passive_note()   # its commands are still checked and counted
        if passive:
            self.get_logger().warning(f"run {self._status.run_id}: {passive}")
        self._publish_status()
        self._publish_state()
        self._arm_loop()
        self._arm_status_timer()

    def _add_stress_publisher(self) -> None:
        """Plants with stress recovery points (the FE corner) also publish ComponentStress."""
        if self._stress_pub is None and self._sim.stresses() is not None:
            self._stress_pub = self.create_publisher(ComponentStress, STRESS_TOPIC, HISTORY_QOS)

    def _replace_timer(self, timer: Timer | None, period_s: float, callback) -> Timer:
        """A new timer in place of ``timer`` (None: there was none)."""
        if timer is not None:
            self.destroy_timer(timer)
        return self.create_timer(period_s, callback)

    def _arm_loop(self) -> None:
        """Arm the loop of the mode.

        Lockstep's watchdog, realtime's stepping thread (and the timer that sees it end the
        run), free mode's batches.
        """
        mode = self._cfg["mode"]
        self._set_step_period()
        if mode == "lockstep":
            period, tick = self._supervisor.arm_watchdog(), self._lockstep_watchdog
        elif mode == "realtime":
            if not self._supervisor.awaiting_first_command():
                self._start_stepping()      # else at the first command (_on_command) or its timeout
            period, tick = STEPPING_WATCH_PERIOD_S, self._watch_stepping
        else:
            period, tick = 0.0, self._free_tick
        self._loop_timer = self._replace_timer(self._loop_timer, period, tick)

    def _set_step_period(self) -> None:
        """Tell the supervisor the wall time between two realtime steps: a longer gap is a stalled process."""
        realtime = self._cfg["mode"] == "realtime"
        self._supervisor.step_period_s = (self._sim.scenario.control_period_s / self._cfg["real_time_factor"]
                                          if realtime else 0.0)

    def _start_stepping(self) -> None:
        """Realtime: the next step is due one period (at real_time_factor) from now.

        A run's clock starts at its first command (the answer to its first state), so its
        first period is under control; without one, after command_timeout_s, with the
        fail-safe engaged.
        """
        self._stop_stepping()
        dt_s, rtf = self._sim.scenario.control_period_s, self._cfg["real_time_factor"]
        schedule = Schedule(dt_s, rtf, time.monotonic() + dt_s / rtf, self._sim.step_index + 1)
        priority, cpus = self._os_scheduling
        self._stepper = SteppingThread(self._realtime_step, schedule, self._timing, clock=time.monotonic,
                                       priority=priority, cpus=cpus)
        # the executor takes the commands: one level below the stepping thread, so that it
        # cannot hold the GIL preempted while the stepping thread waits for it
        self._executor_priority_undo = hold_fifo_priority(max(1, priority - 1) if priority else 0)
        self._stepper.start()
        for warning in self._stepper.os_warnings:
            self.get_logger().warning(warning)

    def _stop_stepping(self) -> SteppingThread | None:
        """Stop and join the stepping thread (executor thread only); the step in flight completes.

        The thread stopped (None: there was none).
        """
        stepper, self._stepper = self._stepper, None
        if stepper is not None and not stepper.stop(timeout_s=SHUTDOWN_ACK_TIMEOUT_S):
            self.get_logger().error(f"the stepping thread did not stop within {SHUTDOWN_ACK_TIMEOUT_S:g} s")
        self._executor_priority_undo()
        self._executor_priority_undo = _priority_unchanged
        return stepper

    def _arm_status_timer(self) -> None:
        """Run the periodic status on the wall clock, not per step.

        A stalled loop still reports, and a loop far faster than real time does not spend
        its time on status.
        """
        self._status_timer = self._replace_timer(self._status_timer, self._cfg["status_period_s"],
                                                 self._publish_status)

    def _end_run(self, state: int, message: str) -> None:
        """Stop the loop and publish the final (latched) status."""
        self._stop_stepping()
        self._run_state = state
        for timer in (self._loop_timer, self._status_timer):
            if timer is not None:
                self.destroy_timer(timer)
        self._loop_timer = self._status_timer = None
        self._report_rejections()
        s = self._status
        s.message = message or s.message
        summary = "; ".join(filter(None, (
            f"{self._sim.step_index} steps, {self._sim.t_s:g} s simulated, RTF {self._rtf():.2f}, "
            f"{self._supervisor.counters.summary()}", self._passive_note())))
        if state == FINISHED:
            self.get_logger().info(f"run {s.run_id} finished: {summary}")
        else:
            self.get_logger().error(f"run {s.run_id} {'aborted' if state == ABORTED else 'faulted'}: {message} "
                                    f"({summary})")
        self._publish_status()
        if state != ABORTED and self._cfg["shutdown_on_finish"]:
            self._shutdown_timer = self.create_timer(0.2, self._shutdown_when_delivered)

    def _finish(self) -> None:
        self._end_run(FINISHED, "")

    def _fault(self) -> None:
        bad = [f"{name} = {value!r}" for name, value in zip(self.field_names, self._sim.values.tolist())
               if not math.isfinite(value)]
        self._end_run(FAULT, f"plant state went non-finite at seq {self._sim.step_index} "
                             f"(t = {self._sim.t_s:g} s): {', '.join(bad)}; the run is stopped")

    def on_shutdown(self, reason: str = "shutdown") -> None:
        """End a run that has not ended as ABORTED: the node is going down.

        run_node calls this with the signal's name; the latched status reaches the
        subscribers before exit.
        """
        if self._run_state in (IDLE, RUNNING):
            where = (f"at seq {self._sim.step_index} of {self._sim.n_steps}" if self._run_state == RUNNING
                     else "before the run started")
            self._start_timer.cancel()
            self._end_run(ABORTED, f"aborted by {reason} {where}")
            self._status_pub.wait_for_all_acked(Duration(seconds=ABORT_ACK_TIMEOUT_S))

    def _shutdown_when_delivered(self) -> None:
        """Shut down once every subscriber has acknowledged the last samples.

        That is the last states and the FINISHED status (or SHUTDOWN_ACK_TIMEOUT_S
        passed): a reliable sample lost on the
        wire is sent again only while this writer lives, so exiting at once can lose the
        end of a recording.
        """
        self.destroy_timer(self._shutdown_timer)
        deadline = time.monotonic() + SHUTDOWN_ACK_TIMEOUT_S      # one budget for all publishers
        for pub in (self._state_pub, self._stress_pub, self._status_pub):
            wait = Duration(seconds=max(0.0, deadline - time.monotonic()))
            if pub is not None and not pub.wait_for_all_acked(wait):
                self.get_logger().warning(f"{pub.topic_name}: not every subscriber acknowledged the last samples "
                                          f"within {SHUTDOWN_ACK_TIMEOUT_S:g} s; shutting down anyway")
        self.context.try_shutdown()

    def _on_reset(self, request, response):
        """Start a new run of the scenario parameters; never raises.

        A scenario that cannot be built, or a graph that is not free, answers
        success=false with the reason and the previous scenario stays.
        """
        try:
            occupied = self._graph_occupied()
            if occupied:
                raise ParameterError(f"reset refused: this simulator needs {occupied}")
            sim = self._build(self._scenario_values)
        except ParameterError as exc:
            self.get_logger().error(str(exc))
            response.success, response.message = False, str(exc)
            return response
        self._stop_stepping()            # the stepping thread steps the old simulation until here
        self._sim = sim
        self._add_stress_publisher()
        self._status.run_id += 1
        self._start_timer.cancel()
        self._start()
        response.success, response.message = True, f"run {self._status.run_id} started"
        return response

    # --- commands -----------------------------------------------------------------------
    def _on_command(self, msg, message_info: dict) -> None:
        if self._run_state != RUNNING:
            return
        command = self._read_command(msg)
        gid = gid_bytes(message_info["publisher_gid"])
        sup = self._supervisor
        locked = sup.locked_publisher
        verdict = sup.check(command, gid)
        if verdict is Verdict.ACCEPTED and self._cfg["mode"] == "lockstep":
            if locked != gid:
                self._log_lock(gid, command.controller, locked)
            self._step(command.current_a)
        elif verdict is Verdict.ACCEPTED and self._stepper is None and self._cfg["mode"] == "realtime":
            self._start_stepping()          # the run's first command: its clock starts
        elif verdict is Verdict.INVALID and sup.first_out_of_range(command):
            lo, hi = self._current_range_a
            self.get_logger().warning(
                f"controller '{command.controller}' commands {command.current_a!r} A at seq {command.seq}, outside "
                f"the damper's {lo:g}-{hi:g} A of plant '{self._plant_name}': its current range exceeds the "
                "plant's; such commands are rejected")
        elif verdict is Verdict.FOREIGN and sup.failsafe_active:
            # the locked controller is silent: a restarted one may be knocking
            now = time.monotonic()
            if now - self._relock_checked_at >= RELOCK_CHECK_PERIOD_S:
                self._relock_checked_at = now
                self._release_lock_if_gone()

    def _log_lock(self, gid: bytes, controller: str, previous: bytes | None) -> None:
        log = self.get_logger()
        new = f"controller '{controller}', {describe_publisher(self, self.command_topic, gid)}"
        if previous is not None:
            old = describe_publisher(self, self.command_topic, previous)
            log.warning(f"run {self._status.run_id}: {new} took over from {old}, silent for command_timeout_s "
                        f"({self._cfg['command_timeout_s']:g} s)")
            return
        log.info(f"run {self._status.run_id} locked onto {new}")
        publishers = publisher_nodes(self, self.command_topic)
        if len(publishers) > 1:
            nodes = ", ".join(sorted(publishers.values()))
            log.warning(f"{len(publishers)} publishers on {self.command_topic} (nodes {nodes}): the others' commands "
                        "are rejected in this run")

    def _release_lock_if_gone(self) -> None:
        """The locked controller has left the graph: the next valid command's publisher is locked onto."""
        locked = self._supervisor.locked_publisher
        if locked is not None and locked not in publisher_nodes(self, self.command_topic):
            self._supervisor.release_lock()
            self.get_logger().warning(f"the controller this run locked onto (publisher {gid_text(locked)}) has "
                                      "left the graph: the next valid command's publisher takes over")

    def _report_rejections(self) -> None:
        """Log what was rejected since the last report, with the reasons (rate-limited by the caller)."""
        r, s, log = self._supervisor.take_rejections(), self._status, self.get_logger()
        invalid = r.invalid_report(self._current_range_a, self._plant_name)
        if invalid is not None:
            s.message = invalid
            log.warning(invalid)
        wrong_seq = r.seq_report()
        if wrong_seq is not None:
            log.warning(wrong_seq)
        if r.foreign:
            locked = describe_publisher(self, self.command_topic, self._supervisor.locked_publisher or b"")
            for gid, n in r.foreign.items():
                s.message = (f"rejected {n} command(s) from {describe_publisher(self, self.command_topic, gid)}: "
                             f"not the controller this run locked onto ({locked})")
                log.warning(s.message)

    def _check_graph(self) -> None:
        """Slow timer: other state publishers, the locked controller still there, rejection reports."""
        self._graph_occupied()
        if self._run_state != RUNNING:
            return
        if self._cfg["mode"] == "lockstep":
            self._release_lock_if_gone()
        self._report_rejections()

    def _on_failsafe(self, active: bool, why: str) -> None:
        """Log a fail-safe engagement or release of the supervisor; every change goes out in a status.

        From the executor thread, or the stepping thread in realtime (which only logs and
        publishes). The engagement's message is cleared at the release. Lockstep re-arms
        its watchdog: the wait it times depends on it.
        """
        if active:
            self._status.message = self._failsafe_message = why
            self.get_logger().warning(f"{why}: applying fail-safe current {self._cfg['failsafe_current_a']} A")
        else:
            if self._status.message == self._failsafe_message:
                self._status.message = ""
            self.get_logger().info(why)
        if self._cfg["mode"] == "lockstep":
            self._arm_loop()
        self._publish_status()

    # --- loops --------------------------------------------------------------------------
    def _step(self, current_a: float) -> None:
        sim = self._sim
        sim.advance(current_a)
        finite = self._publish_state()
        if not finite:
            self._fault()
        elif sim.finished:
            self._finish()

    def _looping(self, mode: str) -> bool:
        """Tell whether the run goes on in ``mode``.

        A loop callback of another mode (an event the executor queued before that mode's
        timer was replaced) then does nothing.
        """
        return self._run_state == RUNNING and self._cfg["mode"] == mode

    def _log_stall(self, stalled_before_s: float, then: str = "") -> None:
        """Log the stall the supervisor has just found (any thread)."""
        self.get_logger().warning(
            f"the simulator was not running for {self._supervisor.stalled_s - stalled_before_s:.3g} s before seq "
            f"{self._sim.step_index} (stopped or starved): the command timeout runs afresh from now{then}")

    def _lockstep_watchdog(self) -> None:
        stalled_s = self._supervisor.stalled_s
        expired = self._supervisor.watchdog_expired()
        if self._supervisor.stalled_s - stalled_s > self._cfg["command_timeout_s"]:
            self._log_stall(stalled_s)
        if expired and self._looping("lockstep"):
            why = f"no valid command for seq {self._sim.step_index} within {self._cfg['command_timeout_s']:g} s"
            self._step(self._supervisor.engage(why))

    def _held_current(self) -> float:
        return self._supervisor.held_current(self._sim.step_index, self._sim.scenario.control_period_s)

    def _realtime_step(self) -> int | None:
        """Stepping thread: one step at its deadline; the index of the next, or None at the end.

        It only steps, publishes the state and (through the supervisor) may engage the
        fail-safe; the executor thread sees the end (_watch_stepping) and does the rest.
        """
        sim, sup, stepper = self._sim, self._supervisor, self._stepper
        stalled_s = sup.stalled_s
        sim.advance(self._held_current())
        if sup.stalled_s - stalled_s > self._cfg["command_timeout_s"] and stepper is not None:
            # stopped (or starved) longer than the command timeout: resume at the rate from here, no
            # catch-up burst that the controller could not follow (the time lost stays in the lateness
            # statistics); a shorter stall is caught up step by step
            stepper.reanchor(self._cfg["real_time_factor"])
            self._log_stall(stalled_s, "; the realtime schedule resumes from here")
        if not self._publish_state():
            self._stepping_end = FAULT
            return None
        if sim.finished:
            self._stepping_end = FINISHED
            return None
        return sim.step_index + 1

    def _watch_stepping(self) -> None:
        """Executor thread: start the stepping once the first command is overdue.

        While it runs, compute the next road block ahead; end the run once the stepping
        thread has ended it.
        """
        stepper = self._stepper
        if not self._looping("realtime"):
            return
        if stepper is None:
            if not self._supervisor.awaiting_first_command():
                self._start_stepping()
            return
        if stepper.alive:
            self._sim.prefetch_road()     # the next road block, off the stepping thread's clock
            return
        self._stepper = None
        self._conclude_stepping(stepper)

    def _conclude_stepping(self, stepper: SteppingThread) -> None:
        """Executor thread: end the run as the stepping thread, which has ended, ended it."""
        if stepper.error is not None:
            exc = stepper.error
            self._end_run(FAULT, f"the stepping thread failed at seq {self._sim.step_index}: "
                                 f"{type(exc).__name__}: {exc}; the run is stopped")
        elif self._stepping_end == FAULT:
            self._fault()
        else:
            self._finish()

    def _free_tick(self) -> None:
        for _ in range(self._cfg["free_batch_steps"]):
            if not self._looping("free"):
                return
            self._step(self._held_current())

    # --- publishing ---------------------------------------------------------------------
    def _publish_state(self) -> bool:
        """Publish the current sample; False when it is not finite.

        A non-finite one is published too: the recording shows the blow-up.
        """
        finite = self._fill_state(self._state_msg, self._sim.values, self._plant_name)
        self._supervisor.state_published(self._state_msg.seq)   # before: the answer may come at once
        self._state_pub.publish(self._state_payload())
        stresses = self._sim.stresses() if self._stress_pub is not None else None
        if stresses is not None:
            m = self._stress_msg
            m.header.stamp, m.seq, m.model = self._state_msg.header.stamp, self._state_msg.seq, self._sim.model.name
            m.points, m.axial_pa, m.bending_pa, m.shear_pa, m.von_mises_pa = (
                stresses[0], *(a.tolist() for a in stresses[1:]))
            self._stress_pub.publish(m)
        if self._clock_wanted:
            self._clock_msg.clock = self._state_msg.header.stamp
            self._clock_pub.publish(self._clock_msg)
        return finite

    def _rtf(self) -> float:
        wall = time.monotonic() - self._wall_start if self._run_state != IDLE else 0.0
        return self._sim.t_s / wall if wall > 0 else 0.0

    def _publish_status(self) -> None:
        """Fill and publish the status (any thread: one at a time)."""
        with self._status_lock:
            self._fill_and_publish_status()

    def _fill_and_publish_status(self) -> None:
        # /clock costs a serialisation per step: publish it only while someone listens
        # (checked here, at the status rate, not every step).
        self._clock_wanted = self._cfg["publish_clock"] and self._clock_pub.get_subscription_count() > 0
        s, sup = self._status, self._supervisor
        counts = sup.counters
        s.header.stamp = stamp(self._sim.t_s)
        s.state = self._run_state
        s.scenario = self._sim.scenario.name
        s.plant = self._sim.scenario.plant
        s.mode = self._cfg["mode"]
        s.step = self._sim.step_index
        s.t_s = self._sim.t_s
        s.duration_s = self._sim.scenario.duration_s
        s.current_clamps = self._sim.clamp_count
        s.commands_accepted = counts.accepted
        s.commands_rejected_invalid = counts.rejected_invalid
        s.commands_rejected_seq = counts.rejected_seq
        s.commands_rejected_foreign = counts.rejected_foreign
        s.commands_previous_run = counts.previous_run
        s.command_timeouts = counts.command_timeouts
        fill_timing(s, self._timing.summary())
        s.controller = sup.controller
        s.failsafe_active = sup.failsafe_active
        s.real_time_factor = self._rtf()
        self._status_pub.publish(s)

    @property
    def simulation(self) -> Simulation:
        """The core simulation (tests and in-process tools read results from it)."""
        return self._sim

    @property
    def run_state(self) -> int:
        """IDLE, RUNNING, FINISHED, ABORTED or FAULT (SimStatus.STATE_*)."""
        return self._run_state

    @property
    def status(self) -> SimStatus:
        """The status as last published (tests read its counters)."""
        return self._status


def main(args=None) -> int:
    """``simulator`` executable: exit status 0, or 2 for a parameter it refuses at start-up."""
    return run_node(SimulatorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
