"""Shared by the rostest nodes (the test folder is on their path)."""
import time

from rosgraph_msgs.msg import Log


def error_logged(logs, *needles, timeout=5.0):
    """True once /rosout messages `logs` hold an ERROR (or worse) containing every needle."""
    return until(lambda: any(m.level >= Log.ERROR and all(n in m.msg for n in needles) for m in logs), timeout)


def until(condition, timeout=10.0):
    """True as soon as condition() holds, False after `timeout` s of wall time (a bound on how long a
    failing test waits, not a rate: on a loaded machine a nodelet's reaction takes longer)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return condition()
