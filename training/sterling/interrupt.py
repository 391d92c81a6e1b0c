"""Stop signals as Ctrl-C: SIGTERM (kill, timeout, a queue), SIGINT and SIGHUP raise `Interrupted`
(a KeyboardInterrupt) in the main thread, so that every command unwinds through its cleanup (a
temporary `.part` file is removed, roslaunch is stopped) instead of dying where it stands."""
import contextlib
import logging
import signal
import threading

log = logging.getLogger("sterling")

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A stop signal arrived; `signum` says which."""

    def __init__(self, signum):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def signals_interrupt():
    """The first stop signal raises Interrupted in the main thread (later ones are ignored while the
    cleanup runs). Installed explicitly for SIGINT too: a background job of a non-interactive shell
    starts with SIGINT ignored; an ignored SIGHUP (nohup) stays ignored. Nested uses each restore
    what they replaced."""
    if threading.current_thread() is not threading.main_thread():  # signal.signal works in the main thread only
        yield
        return
    state = {"seen": None}

    def handler(signum, frame):
        if state["seen"] is None:
            state["seen"] = signum
            raise Interrupted(signum)
        log.warning("%s: already stopping", signal.Signals(signum).name)

    # SIGHUP stays ignored where it is (nohup): a benchmark started with `nohup ... &` survives the
    # logout it was started to survive.
    caught = [s for s in STOP_SIGNALS if not (s == signal.SIGHUP and signal.getsignal(s) is signal.SIG_IGN)]
    previous = {s: signal.signal(s, handler) for s in caught}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
