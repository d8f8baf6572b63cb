"""bridge_demo's wait for the target's first sample: a wedged graph fails in seconds, with
every process's stacks in its log."""

import sys
import time

import pytest

from prr_experiments.bridge_demo import FIRST_SAMPLE, _wait_first_sample, start_logged

SLEEPER = (
    "import faulthandler, signal, time\n"
    "faulthandler.register(signal.SIGUSR1, all_threads=True)\n"
    "print('up', flush=True)\n"
    "time.sleep(120)\n"
)


def _sleeper(log):
    p = start_logged([sys.executable, "-c", SLEEPER], log)
    end = time.monotonic() + 30
    while "up" not in log.read_text():  # its SIGUSR1 handler is in place
        assert time.monotonic() < end and p.poll() is None
        time.sleep(0.02)
    return p


@pytest.fixture
def procs(tmp_path):
    started = []
    yield lambda name: started.append(_sleeper(tmp_path / f"{name}.log")) or started[-1]
    for p in started:
        p.kill()
        p.wait()


def test_no_first_sample_dumps_every_stack_and_raises(procs):
    bridge, dev = procs("bridge"), procs("dev")
    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="took no sample from udp_device within 1 s"):
        _wait_first_sample(bridge, dev, [bridge], 1.0)
    assert time.monotonic() - t0 < 10.0
    for p in (bridge, dev):
        text = p.log_path.read_text()
        assert "most recent call first" in text
        assert 'File "<string>", line 4' in text  # where it waits: the sleep
        assert p.poll() is None  # the dump does not stop it


def test_the_first_sample_ends_the_wait(procs):
    bridge, dev = procs("bridge"), procs("dev")
    with open(bridge.log_path, "a") as f:
        f.write(f"[INFO] first sample 0 from the target; {FIRST_SAMPLE} 5 ns (wall)\n")
    t0 = time.monotonic()
    _wait_first_sample(bridge, dev, [bridge], 30.0)
    assert time.monotonic() - t0 < 1.0


def test_a_device_that_ended_ends_the_wait(tmp_path, procs):
    bridge = procs("bridge")
    dev = start_logged([sys.executable, "-c", "raise SystemExit(3)"], tmp_path / "dev.log")
    dev.wait(30)
    _wait_first_sample(bridge, dev, [bridge], 30.0)
    assert dev.returncode == 3
