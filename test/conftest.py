"""Test-session isolation for ROS 2 (a unique domain, localhost-only discovery, temp logs)
and the skip policy (any skip not allowed below fails the session; see test/README.md).

The ROS environment is set before any test imports rclpy, so that parallel sessions on one
machine (CI, a developer, a benchmark) never see each other's nodes.
"""
import os
import tempfile

import pytest

from ros_domain import claim_domain_id

_LOG_DIR = tempfile.mkdtemp(prefix="suspension_test_ros_log_")
# Claimed, not derived from the pid alone: two sessions on one host never share a domain.
os.environ["ROS_DOMAIN_ID"] = str(claim_domain_id(1, 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_LOG_DIR"] = _LOG_DIR
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
# Tests SIGKILL and SIGSTOP node processes. With Fast DDS's shared-memory transport a writer killed
# mid-write can leave its readers' ports blocked for the rest of the session (eProsima/Fast-DDS#5469:
# later processes then discover each other but no data flows), so the suite's cross-process
# traffic goes over UDP loopback. Set FASTDDS_BUILTIN_TRANSPORTS yourself to test another transport.
os.environ.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")


# Skip policy: a skipped test is a hidden failure (the message package, rclpy and every
# module of the suite are hard dependencies), so any skip fails the session unless it is
# listed here as "node id": "why it may skip". Deselection (-k, -m) is not a skip.
ALLOWED_SKIPS: dict[str, str] = {}

_skipped: list[tuple[str, str]] = []


def _note_skip(report) -> None:
    if report.skipped and report.nodeid not in ALLOWED_SKIPS:
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        _skipped.append((report.nodeid, reason))


def pytest_collectreport(report):
    _note_skip(report)


def pytest_runtest_logreport(report):
    _note_skip(report)


def pytest_sessionfinish(session, exitstatus):
    if _skipped and exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter):
    if _skipped:
        terminalreporter.section("skips not allowed (ALLOWED_SKIPS in test/conftest.py): the session fails", red=True)
        for nodeid, reason in _skipped:
            terminalreporter.write_line(f"SKIPPED {nodeid}: {reason}", red=True)
