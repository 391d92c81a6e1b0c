"""Command-line interface: `/usr/bin/python3 -m sterling <command> [options]`."""
import argparse
import logging

from . import closed_loop, data, training

log = logging.getLogger("sterling")

# Each subcommand's parser is beside its handler (add_<command>, cmd_<command>); this is the order of
# `--help`.
COMMANDS = (data.add_simulate, data.add_extract, training.add_train, training.add_evaluate, training.add_cluster,
            training.add_rank, training.add_fit_utility, training.add_export, training.add_train_cost,
            closed_loop.add_benchmark, closed_loop.add_hike, closed_loop.add_calibrate,
            closed_loop.add_check_worlds, closed_loop.add_drive, data.add_gallery)


def build_parser():
    p = argparse.ArgumentParser(prog="python3 -m sterling", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = p.add_subparsers(dest="command", metavar="command")
    for add in COMMANDS:
        add(sub)
    return p


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s", datefmt="%H:%M:%S")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    import signal

    from ..config import ConfigError
    from ..interrupt import signals_interrupt
    from ..io import StepFailed, one_line

    # Bad input is one line naming the file and the fault (the traceback only with -v), never a crash.
    try:
        with signals_interrupt():  # SIGTERM unwinds like Ctrl-C: no .part file left behind
            return args.func(args)
    except ConfigError as exc:
        log.debug("traceback", exc_info=True)
        log.error("%s", one_line(exc, 2000))
        return 2
    except StepFailed as exc:  # a step in its own process failed and printed why
        log.debug("traceback", exc_info=True)
        log.error("%s", one_line(exc, 2000))
        return 1
    except ValueError as exc:  # bad inputs the commands check (shards, options, checkpoints)
        log.debug("traceback", exc_info=True)
        log.error("%s: %s", args.command, one_line(exc, 2000))
        return 2
    except OSError as exc:  # a file that cannot be read or written
        log.debug("traceback", exc_info=True)
        where = f"{exc.filename}: " if exc.filename else ""
        log.error("%s: %s%s", args.command, where, one_line(exc.strerror or exc, 2000))
        return 2
    except KeyboardInterrupt as exc:  # SIGINT, SIGTERM or SIGHUP (interrupt.signals_interrupt)
        signum = getattr(exc, "signum", signal.SIGINT)
        log.error("interrupted (%s)", signal.Signals(signum).name)
        return 128 + signum
