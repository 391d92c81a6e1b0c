"""Thread counts for torch, the Python twin of sterling::model::limitBlasThreads
(include/sterling/model/torch_cost_model.hpp explains why): Debian's torch calls BLAS through
libblas.so.3, OpenBLAS's pthread build, whose own pool of one worker per core is not reached by
torch.set_num_threads and spins in sched_yield between calls. Measured (README "Benchmarks"):
training spent a third of its CPU samples in sched_yield; with the pool held to one thread the
same epochs took 0.9x the wall time and 0.8x the CPU with two torch threads, 0.67x the CPU with
one. So every place that sets torch's threads goes through set_torch_threads, which also holds
OpenBLAS to one thread (torch's OpenMP threads do the parallel work)."""
import ctypes
import os


def limit_blas_threads(threads=1):
    """Holds OpenBLAS's pool to `threads` in this process; False where there is no OpenBLAS (another
    BLAS, nothing to do). One soname, one copy in the process: called before torch is imported
    (jobs.start_process in `python3 -m sterling`) this loads the libopenblas.so.0 that torch's
    libblas.so.3 then binds to; called after, dlopen returns the one torch and OpenCV loaded."""
    try:
        lib = ctypes.CDLL("libopenblas.so.0")
        fn = lib.openblas_set_num_threads
    except (OSError, AttributeError):
        return False
    fn.argtypes, fn.restype = [ctypes.c_int], None
    fn(int(threads))
    return True


def default_threads(ranks=1):
    """torch intra-op threads when the configuration says 0: OMP_NUM_THREADS when it is set (the
    usual convention, e.g. scripts/test.sh gives each parallel pytest process its share of the
    cores), else the cores divided among `ranks` processes."""
    env = os.environ.get("OMP_NUM_THREADS", "").strip()
    if env.isdigit() and int(env) > 0:
        return int(env)
    return max(1, (os.cpu_count() or 1) // max(1, ranks))


def set_torch_threads(threads=0, ranks=1):
    """torch.set_num_threads(threads, or default_threads(ranks) for 0) and OpenBLAS held to one
    thread; returns the count set."""
    import torch

    n = int(threads) if threads and threads > 0 else default_threads(ranks)
    torch.set_num_threads(n)
    limit_blas_threads(1)
    return n
