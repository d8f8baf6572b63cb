"""Which torque command a real-time step applies: the rules of ``udp_device``'s target and
of ``mujoco_plant``'s realtime mode, pure.

- A command answers one sample. One that answers a sample not measured yet is refused, and
  so is one that answers an older sample than the command held now (it came out of order).
- The held command drives a step while it is fresh: it arrived at most the command timeout
  ago, and the sample it answers is at most ``max_age`` samples older than the step's. A
  step without a fresh command gets zero torque.
"""

from __future__ import annotations

FUTURE = "future sample"
OLDER = "older than the applied command"


def refusal(answers: int, sample: int, held: int | None) -> str | None:
    """Why a command answering sample ``answers`` may not replace the held one (answering
    ``held``; None: no command held) at the current sample ``sample``; None if it may.
    Samples as counters or as stamps (ns), all three alike."""
    if answers > sample:
        return FUTURE
    if held is not None and answers < held:
        return OLDER
    return None


def too_old(sample: int, held: int, max_age: int) -> bool:
    """Whether a command answering sample ``held`` is too old (more than ``max_age``
    samples) to drive the step of sample ``sample``."""
    return sample - held > max_age
