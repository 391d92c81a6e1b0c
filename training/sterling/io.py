"""Atomic file output: write to a temporary file next to the target, then rename."""
import contextlib
import os
import tempfile
import warnings


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def publish_permissions(path, directory=False):
    """mkstemp/mkdtemp create private (0600/0700) entries: give them the usual umask-based mode."""
    os.chmod(path, (0o777 if directory else 0o666) & ~_umask())


def folder_beside(path, suffix=".part"):
    """A new private folder next to `path` (on its filesystem, so it can be renamed into place)."""
    parent = os.path.dirname(os.path.abspath(path))
    os.makedirs(parent, exist_ok=True)
    return tempfile.mkdtemp(prefix="." + os.path.basename(os.path.abspath(path)) + ".", suffix=suffix, dir=parent)


def publish_folder(folder):
    """publish_permissions for a folder written privately and the files in it."""
    publish_permissions(folder, directory=True)
    for name in os.listdir(folder):
        publish_permissions(os.path.join(folder, name))


@contextlib.contextmanager
def atomic_path(path):
    """Yields a temporary path in the target's folder; renames it to `path` only on success.

    On any exception the temporary file is removed and `path` is left as it was, so a reader never
    sees a half-written output.
    """
    check_output_file(path)
    folder = os.path.dirname(os.path.abspath(path)) or "."
    base = os.path.basename(path)
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=".part", dir=folder)
    except OSError as exc:  # named by the output, not by the temporary file it never became
        raise InputError(path, f"cannot be written ({exc.strerror or exc})") from None
    os.close(fd)
    try:
        yield tmp
        publish_permissions(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def check_output_file(path, option="--out"):
    """InputError when the file output `path` names an existing folder (os.replace would fail only
    after the work, naming its temporary file). Commands call it before they start."""
    if os.path.isdir(path):
        raise InputError(path, f"is a folder; {option} is the file to write")
    # The nearest folder that exists must be writable (the output, or the folders up to it, are
    # created there): found before the work, not after it.
    folder = os.path.dirname(os.path.abspath(path))
    while not os.path.exists(folder) and os.path.dirname(folder) != folder:
        folder = os.path.dirname(folder)
    if not os.path.isdir(folder):
        raise InputError(path, f"cannot be written: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(path, f"cannot be written: {folder} is not writable (permission denied)")


def atomic_write_bytes(path, data):
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)


def atomic_write_text(path, text):
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_csv(path, rows):
    """A CSV of dicts (the first row's keys are the columns), written atomically."""
    import csv

    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


# --- input files ---------------------------------------------------------------------------------------

class InputError(ValueError):
    """An input file is missing, unreadable or not what the command needs: ``<file>: <problem>``, one line."""

    def __init__(self, path, problem):
        self.path, self.problem = path, one_line(problem)
        super().__init__(f"{path}: {self.problem}")

    def __reduce__(self):  # picklable, as ConfigError: a worker's error must reach the parent
        return type(self), (self.path, self.problem)


class StepFailed(RuntimeError):
    """A step a command runs (another sterling command in its own process) failed and has printed its
    own error: the command reports it in one line and exits 1, without a traceback."""


def one_line(text, limit=400):
    """An exception's text on one line (library messages often span several), shortened to `limit`."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_input_file(path):
    """InputError unless `path` is a readable regular file."""
    if not os.path.exists(path):
        raise InputError(path, "no such file")
    if os.path.isdir(path):
        raise InputError(path, "is a folder, expected a file")
    if not os.access(path, os.R_OK):
        raise InputError(path, "cannot be read (permission denied)")


def read_torch(path, map_location="cpu"):
    """torch.load(path) with every failure an InputError naming the file: missing, not a torch file,
    truncated or corrupt."""
    import torch

    check_input_file(path)
    with open(path, "rb") as f:
        magic = f.read(4)
    if not magic:
        raise InputError(path, "empty file (truncated?), expected a torch file")
    try:
        with warnings.catch_warnings():  # a TorchScript file: the caller says what it is, in one line
            warnings.filterwarnings("ignore", message=".*looks like a TorchScript archive")
            return torch.load(path, map_location=map_location)
    except Exception as exc:  # noqa: BLE001 - torch raises many types (RuntimeError, UnpicklingError, EOFError...)
        # torch.save writes a zip archive (legacy files: a pickle, protocol 2): a file that starts like
        # one and does not load is damaged; anything else was never a torch file.
        if magic == b"PK\x03\x04" or magic[:1] == b"\x80":
            raise InputError(path, f"truncated or corrupt torch file ({exc})") from None
        raise InputError(path, f"not a torch file ({exc})") from None
