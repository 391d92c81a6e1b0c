"""Shared by the rostest nodes (the test folder is on their path)."""
import time

from rosgraph_msgs.msg import Log


def error_logged(logs, *needles, timeout=5.0):
    """True once /rosout messages `logs` hold an ERROR (or worse) containing every needle."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if any(m.level >= Log.ERROR and all(n in m.msg for n in needles) for m in logs):
            return True
        time.sleep(0.05)
    return False
