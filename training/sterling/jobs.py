"""Independent jobs in parallel processes (a bag each for `simulate` and `extract`, a trial each for
`benchmark`, `check-worlds` and `calibrate`); the default number of worker processes of every
parallel command; and what every process of the package applies at start."""
import os


def start_process():
    """The process-wide settings of `python3 -m sterling` and of each of its worker processes (a
    spawned worker does not run the main module's start): glibc malloc tuned for inference
    (sterling/allocator.py) and OpenBLAS's own thread pool held to one thread (sterling/threads.py)."""
    from .allocator import tune_allocator_for_inference
    from .threads import limit_blas_threads

    tune_allocator_for_inference()
    limit_blas_threads(1)


def map_jobs(fn, jobs, workers):
    """Yields `fn(job)` for every job, in completion order: in `workers` spawned processes when
    workers > 1 and there is more than one job, else in this process (in order). `fn` must be a
    module-level function and every job picklable; a job's exception is re-raised here, and a
    worker that dies (killed, out of memory) is a StepFailed, not a hang."""
    if not (workers > 1 and len(jobs) > 1):
        for job in jobs:
            yield fn(job)
        return
    import concurrent.futures as cf
    import functools
    import multiprocessing as mp

    from .io import StepFailed

    # spawn, not fork: a forked child inherits the parent's locks and threads (rospy, tqdm).
    pool = cf.ProcessPoolExecutor(min(workers, len(jobs)), mp_context=mp.get_context("spawn"),
                                  initializer=_start_worker)
    try:
        futures = [pool.submit(functools.partial(_in_worker, fn), job) for job in jobs]
        for fut in cf.as_completed(futures):
            try:
                yield fut.result()
            except cf.process.BrokenProcessPool as exc:
                raise StepFailed(f"a worker process died before its job finished ({exc})") from None
    except BaseException:
        # Stopped early (an error, Ctrl-C, SIGTERM): the running jobs are stopped too, not waited
        # for; each removes its temporary output (_in_worker).
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _start_worker():
    """A worker starts as `python3 -m sterling` does; idle, it leaves Ctrl-C to the parent, which
    then stops the pool."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    start_process()


def _in_worker(fn, job):
    """A worker's job with stop signals as Ctrl-C, so that its cleanup runs (a `.part` file is
    removed) when the parent stops the pool or the operator presses Ctrl-C; the worker then exits
    quietly (the parent reports the interruption)."""
    from .interrupt import signals_interrupt

    try:
        with signals_interrupt():
            return fn(job)
    except KeyboardInterrupt as exc:
        os._exit(128 + getattr(exc, "signum", 2))


def default_workers():
    """Parallel processes when --workers is not given (simulate, extract, benchmark, calibrate,
    check-worlds): up to 2 (each job uses more than one thread)."""
    return min(os.cpu_count() or 1, 2)
