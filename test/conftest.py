"""Shared fixtures and DDS isolation for the whole test tree."""

import os
import random
import shutil
import signal
import tempfile
import time
import uuid

import pytest
from helpers import dds

_USED_DOMAINS: set[int] = set()


def _free_domain() -> int:
    """A random ROS domain in 1..101 that no process on this host uses now, and that no
    earlier module of this session used while another is left."""
    domains = list(range(1, 102))
    random.SystemRandom().shuffle(domains)
    free = [d for d in domains if not dds.in_use(d)] or domains
    d = next((d for d in free if d not in _USED_DOMAINS), free[0])
    _USED_DOMAINS.add(d)
    return d


# DDS isolation for every test session: loopback only, a random free domain, logs in a
# temp dir. A domain set by hand stays for the whole session; else each test module gets
# a fresh one (_no_participant_outlives_its_module).
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
PINNED_DOMAIN = "ROS_DOMAIN_ID" in os.environ
os.environ.setdefault("ROS_DOMAIN_ID", str(_free_domain()))
LOG_DIR = os.environ["ROS_LOG_DIR"] = tempfile.mkdtemp(prefix="prr_ros_log_")
SESSION = "PRR_TEST_SESSION"
"""Environment variable that every process this session starts inherits (orphans too)."""
os.environ[SESSION] = uuid.uuid4().hex


def pytest_report_header(config):
    if PINNED_DOMAIN:
        return (
            f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} set beforehand: every test module "
            "runs on it (unset it for a domain of each module's own)"
        )
    return None


def pytest_sessionfinish(session, exitstatus):
    """A passing session takes its ROS logs with it; a failing one keeps them."""
    if exitstatus == 0:
        shutil.rmtree(LOG_DIR, ignore_errors=True)


def pytest_terminal_summary(terminalreporter, exitstatus):
    if exitstatus != 0:
        terminalreporter.write_line(f"ROS logs of this session: {LOG_DIR}")


@pytest.fixture(scope="session")
def params():
    from prr_model.params import load_params

    return load_params()


INTEGRATION = os.path.join(os.path.dirname(os.path.abspath(__file__)), "integration")


def pytest_collection_modifyitems(config, items):
    """Everything under test/integration/ (graph, process, closed-loop and the long fuzz and
    rendering tests) is marked ``integration``: ``make test-fast`` runs the rest, ``make
    test`` runs all."""
    for item in items:
        if str(item.path).startswith(INTEGRATION + os.sep):
            item.add_marker(pytest.mark.integration)


LEFT_OVER_WAIT = 15.0
"""Wall s a module's processes get to leave the domain after its last test (a node stops
within its own 10 s shutdown budget)."""


@pytest.fixture(autouse=True, scope="module")
def _no_participant_outlives_its_module():
    """After each test module, no other process holds a participant on this session's
    domain. One this session started is killed, and the module errors naming it; one from
    outside (a domain set by hand, another session) is named, and left alone.

    Rather than a slow cascade through every later graph test (from the 33rd participant on,
    nobody discovers anybody), the module that leaked fails.

    Unless the domain was set by hand, the module runs on a domain of its own. What a
    module's killed processes leave behind, such as Fast DDS shared-memory ports (named by
    domain and participant id) whose lock a SIGKILLed process held, then meets no later
    module's participants.
    """
    if not PINNED_DOMAIN:
        os.environ["ROS_DOMAIN_ID"] = str(_free_domain())
    yield
    domain, me = int(os.environ["ROS_DOMAIN_ID"]), os.getpid()
    end = time.monotonic() + LEFT_OVER_WAIT
    while True:
        others = [p for p in dds.participants(domain) if p != me]
        if not others or time.monotonic() > end:
            break
        time.sleep(0.2)
    if others:
        ours = [p for p in others if dds.has_env(p, SESSION, os.environ[SESSION])]
        said = {
            p: (
                "this session's: killed" if p in ours else "not this session's",
                dds.command(p)[-160:],
            )
            for p in others
        }
        for p in ours:
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass
        pytest.fail(f"processes left on ROS domain {domain} after this module: {said}")
