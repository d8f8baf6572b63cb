"""Shared fixtures and DDS isolation for the whole test tree."""

import os
import random
import tempfile

import pytest

# DDS isolation for every test session: loopback only, a random domain, logs in a temp dir.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 101)))
os.environ["ROS_LOG_DIR"] = tempfile.mkdtemp(prefix="prr_ros_log_")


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
