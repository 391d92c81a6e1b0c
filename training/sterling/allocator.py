"""glibc malloc settings for inference, the Python twin of sterling::model::tuneAllocatorForInference
(include/sterling/model/torch_cost_model.hpp explains why): each forward allocates tens of MB of
activations, which glibc's defaults serve from fresh mmap pages (faulted in and zeroed every time)
until some large free happens to raise its dynamic threshold. The CLI applies it at start, so
training, the benchmark's trials and `drive` get the fast path without an environment variable."""
import ctypes
import ctypes.util

M_TRIM_THRESHOLD = -1  # <malloc.h>
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD = 128 << 20  # bytes, as AllocatorTuning's defaults
TRIM_THRESHOLD = 256 << 20


def tune_allocator_for_inference(mmap_threshold=MMAP_THRESHOLD, trim_threshold=TRIM_THRESHOLD):
    """Applies the settings to this process; False where it cannot (not glibc)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return mallopt(M_MMAP_THRESHOLD, int(mmap_threshold)) == 1 and mallopt(M_TRIM_THRESHOLD, int(trim_threshold)) == 1
