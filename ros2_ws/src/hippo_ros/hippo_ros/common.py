"""Helpers shared by the suite's nodes (this module imports rclpy; hippo_core does not).

* ``ParameterSpec`` + ``declare_parameters``: every parameter with a descriptor (description, range,
  read-only) and a validator whose reason reaches the caller. The set-parameters callback is
  registered *before* declaring, so a bad ``-p name:=value`` at start-up is rejected too
  (shared/docs/ros2-jazzy-from-pypi.md).
* stamp conversions that keep time in integer nanoseconds, as the headless sampled loop does.
* ``run_node``: a main() that exits cleanly on Ctrl-C / SIGTERM, also during construction.
"""
from __future__ import annotations

import array
import dataclasses
import math
import os
import sys
from typing import Any, Callable, Optional, Sequence

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hippo_core.conventions import ns_from_stamp  # noqa: F401 - re-exported for the nodes

# Subscriptions: reliable and deep enough that a lockstep tick is never dropped once matched.
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE)
# Publishers: the same, plus transient local with a history of 100, so a subscriber that asks for
# transient local (the recorder) gets what went out while discovery was still matching it; volatile
# subscribers are compatible and get no history.
PUBLISHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
@dataclasses.dataclass
class ParameterSpec:
    name: str
    default: Any
    description: str
    low: Optional[float] = None        # inclusive range for numbers (also each entry of an array)
    high: Optional[float] = None
    low_exclusive: bool = False
    choices: Optional[Sequence[str]] = None
    read_only: bool = False
    length: Optional[int] = None       # required array length
    validate: Optional[Callable[[Any], Optional[str]]] = None   # returns a reason, or None if fine
    unit: str = ""

    def descriptor(self) -> ParameterDescriptor:
        text = self.description + (f" [{self.unit}]" if self.unit else "")
        if self.choices:
            text += f" (one of: {', '.join(self.choices)})"
        d = ParameterDescriptor(name=self.name, description=text, read_only=self.read_only)
        if isinstance(self.default, bool):
            d.type = ParameterType.PARAMETER_BOOL
        elif isinstance(self.default, int) and self.low is not None and self.high is not None:
            d.type = ParameterType.PARAMETER_INTEGER
            d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
        elif isinstance(self.default, float):
            d.type = ParameterType.PARAMETER_DOUBLE
            if self.low is not None and self.high is not None and not self.low_exclusive:
                d.floating_point_range = [FloatingPointRange(from_value=float(self.low), to_value=float(self.high), step=0.0)]
        if self.low is not None or self.high is not None:
            lo = "(" if self.low_exclusive else "["
            d.additional_constraints = f"range {lo}{self.low}, {self.high}]"
        return d

    def check(self, value) -> Optional[str]:
        """The reason ``value`` is not acceptable, or None."""
        values = value if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else [value]
        values = list(values)
        if self.length is not None and len(values) != self.length:
            return f"'{self.name}' needs {self.length} values, got {len(values)}"
        if self.choices is not None and value not in self.choices:
            return f"'{self.name}' = '{value}' is not valid; valid values: {', '.join(self.choices)}"
        for v in values:
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                if not math.isfinite(v):
                    return f"'{self.name}' must be finite, got {v}"
                if self.low is not None and (v < self.low or (self.low_exclusive and v == self.low)):
                    return f"'{self.name}' = {v} is out of range {'(' if self.low_exclusive else '['}{self.low}, {self.high}]"
                if self.high is not None and v > self.high:
                    return f"'{self.name}' = {v} is out of range {'(' if self.low_exclusive else '['}{self.low}, {self.high}]"
        if self.validate is not None:
            return self.validate(value)
        return None


def declare_parameters(node, specs: Sequence[ParameterSpec], validate: Optional[Callable[[dict], Optional[str]]] = None,
                       apply: Optional[Callable[[dict], None]] = None):
    """Register validation and application, then declare ``specs``; returns {name: value}.

    The ros2/demos ``set_parameters_callback`` pattern: the on-set callback only *validates* (each
    spec's range, length, choices and validator, then ``validate(merged)`` on the node's values with
    the changes merged in, which may veto with a reason); the post-set callback *applies* the accepted
    changes (``apply({name: value})``). The on-set callback is registered before declaring, so a bad
    ``-p name:=value`` override at start-up is rejected with the same reason
    (shared/docs/ros2-jazzy-from-pypi.md); ``apply`` runs for run-time changes only (the node reads
    its start-up values from the returned dict).
    """
    by_name = {s.name: s for s in specs}
    state = {"declared": False}
    values = {}

    def on_set(params):
        changes = {}
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue
            reason = spec.check(p.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            changes[p.name] = p.value
        if state["declared"] and changes and validate is not None:
            reason = validate({**values, **changes})
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def post_set(params):
        changes = {p.name: p.value for p in params if p.name in by_name}
        if not state["declared"] or not changes:
            return
        values.update(changes)
        if apply is not None:
            apply(changes)

    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(post_set)
    for s in specs:
        values[s.name] = node.declare_parameter(s.name, s.default, s.descriptor()).value
    state["declared"] = True
    return dict(values)


def reason_of(parse: Callable[[Any], Any]) -> Callable[[Any], Optional[str]]:
    """A ParameterSpec ``validate`` from a parser that raises ValueError: its message, or None."""
    def check(value):
        try:
            parse(value)
        except ValueError as exc:
            return str(exc)
        return None
    return check


def wanted(pub, lazy: bool = True) -> bool:
    """A lazy publisher's test, the ROS idiom (image_transport's lazy publishers): build and publish a
    message only while some subscription is matched (a viewer, a recorder: a subscriber like any
    other); ``lazy`` False (the node's ``lazy_publishers`` parameter): always. About 2 µs here, against
    30 µs or more to build and serialise an Odometry nobody reads (docs/reliability.md §3)."""
    return not lazy or pub.get_subscription_count() > 0


LAZY_PUBLISHERS = ParameterSpec(
    "lazy_publishers", True, "publish the topics nobody needs to run (diagnostics, ground truth, "
    "visualisation) only while some subscription is matched; false: always, so that a recorder whose "
    "subscriptions the publishers match only after the first ticks still gets them from the publishers' "
    "history (a writer counts a new reader some 50-150 ms after the reader sees the writer: "
    "docs/reliability.md §3; launch.sh --record sets false)")


def f64_sequence(values) -> array.array:
    """An ``array.array('d')``: the fast path of the generated setters of unbounded float64[] fields
    (a list is checked element by element in Python). Fixed-size float64[N] fields take a float64
    numpy array of size N the same way."""
    a = array.array("d")
    a.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return a


def parameter_value(pv):
    """The Python value of an rcl_interfaces/ParameterValue (None when not set)."""
    t = pv.type
    return {ParameterType.PARAMETER_BOOL: lambda: pv.bool_value,
            ParameterType.PARAMETER_INTEGER: lambda: pv.integer_value,
            ParameterType.PARAMETER_DOUBLE: lambda: pv.double_value,
            ParameterType.PARAMETER_STRING: lambda: pv.string_value,
            ParameterType.PARAMETER_DOUBLE_ARRAY: lambda: list(pv.double_array_value),
            ParameterType.PARAMETER_INTEGER_ARRAY: lambda: list(pv.integer_array_value),
            ParameterType.PARAMETER_BOOL_ARRAY: lambda: list(pv.bool_array_value),
            ParameterType.PARAMETER_STRING_ARRAY: lambda: list(pv.string_array_value)}.get(t, lambda: None)()


def stamp_from_ns(ns: int) -> Time:
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def seconds_from_ns(ns: int) -> float:
    """Float seconds exactly as the headless sampled loop forms them: (k·period_ns)/1e9."""
    return ns / 1e9


def make_executor(context=None):
    """The executor the nodes spin in: ``rclpy.experimental.EventsExecutor`` (2.5–3× less overhead
    per callback than the SingleThreadedExecutor in this rclpy; only ``spin_once`` loops are used,
    its ``spin()`` is broken in the Jazzy wheels), or the SingleThreadedExecutor with
    HIPPO_EXECUTOR=single."""
    kind = os.environ.get("HIPPO_EXECUTOR", "events")
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor

            return EventsExecutor(context=context)
        except ImportError:  # pragma: no cover - older rclpy
            pass
    return SingleThreadedExecutor(context=context)


def close_nodes(executor=None, nodes=(), context=None) -> None:
    """Take nodes down in the one order that leaves nothing behind: the executor shut down first, then
    the nodes destroyed, then the context (``rclpy.try_shutdown``). rclpy's EventsExecutor keeps a
    destroyed node's endpoints alive until it is shut down itself; torn down implicitly afterwards (at
    the return of the function that held it, the node destroyed and the context shut down) it hung a
    node's exit in ``EventHandler.__exit__`` (docs/reliability.md §5). An error of one step does not
    stop the next; the first is raised at the end."""
    steps = ([executor.shutdown] if executor is not None else []) + [n.destroy_node for n in nodes]
    first = None
    for step in steps + [lambda: rclpy.try_shutdown(context=context)]:
        try:
            step()
        except Exception as exc:  # noqa: BLE001 - the nodes and the context still go down
            first = first or exc
    if first is not None:
        raise first


def stacks_on_sigusr1() -> None:
    """SIGUSR1 writes every thread's stack to stderr (faulthandler, also while the main thread is stuck in
    C): the launcher sends it to a node that has not stopped on SIGINT, before it kills it, so the
    node's log says where it hung."""
    import faulthandler
    import signal

    if hasattr(signal, "SIGUSR1"):
        faulthandler.register(signal.SIGUSR1, all_threads=True)


# The suite's Fast DDS profile (docs/reliability.md §5, §6): writers without piggyback heartbeats (their
# periodic heartbeat every 0.1 s instead) that suppress NACKs for 10 ms, participants announcing
# themselves every 0.25 s.
DDS_PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "fastdds.xml")


def use_dds_profile() -> str:
    """Give this process's participants the suite's Fast DDS profile (``DDS_PROFILE``) unless a profile
    of one's own is set (FASTRTPS_DEFAULT_PROFILES_FILE); call it before ``rclpy.init``, as ``run_node``
    and the recorder do. Returns the profile in effect."""
    return os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", DDS_PROFILE)


def run_node(factory: Callable[..., Any], args=None) -> int:
    """Create the node with ``factory()``, spin until it says ``done`` or the process is stopped.

    SIGINT and SIGTERM end it cleanly with exit code 0, also while the node is still being built.
    The signals are handled in Python (rclpy's own handlers are off): the spin loop returns at least
    every 0.1 s, sees the request and leaves, then the node is destroyed and the context shut down.
    (With rclpy's handlers the EventsExecutor's spin_once occasionally missed a SIGINT here.)
    A node may set ``exit_code`` (e.g. the simulator after a divergence). The process takes the
    suite's Fast DDS profile (``use_dds_profile``).
    """
    import signal

    from rclpy.signals import SignalHandlerOptions

    stacks_on_sigusr1()

    stop = {"signal": None}

    def on_signal(signum, frame):
        stop["signal"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    use_dds_profile()
    rclpy.init(args=args if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = None
    code = 0
    try:
        node = factory()
        executor = make_executor()
        executor.add_node(node)
        # rclpy.ok() once: it takes the context's lock (5-10 us here, once per callback in the loop); a
        # shutdown of the context from elsewhere raises ExternalShutdownException from spin_once
        while rclpy.ok() and not getattr(node, "done", False) and stop["signal"] is None:
            executor.spin_once(timeout_sec=0.1)
            while not getattr(node, "done", False) and stop["signal"] is None:
                executor.spin_once(timeout_sec=0.1)
        code = int(getattr(node, "exit_code", 0))
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except Exception as exc:  # noqa: BLE001 - report and exit non-zero
        if stop["signal"] is not None or not rclpy.ok():
            code = 0           # stopped while being built
        else:
            print(f"[{getattr(factory, '__name__', 'node')}] error: {exc}", file=sys.stderr, flush=True)
            code = 1
    finally:
        try:
            close_nodes(executor, [node] if node is not None else [])
        except Exception as exc:  # noqa: BLE001 - report and exit non-zero
            print(f"[{getattr(factory, '__name__', 'node')}] error while closing: {exc}", file=sys.stderr, flush=True)
            code = code or 1
    return code
