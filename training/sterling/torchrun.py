"""`torchrun` for Debian 12: `/usr/bin/python3 -m sterling.torchrun [torchrun options] -m sterling train ...`.

Debian's torch 1.13 and Python 3.11 do not agree on `torchrun`'s stdout/stderr redirect settings:
torch's `Std.from_str` finds the flag by iterating the IntFlag, and Python 3.11 no longer yields the
zero member (NONE) or combined ones (ALL), so the default `--redirects 0` becomes None and every
launch fails with "AttributeError: 'NoneType' object has no attribute 'get'" in `to_map` (also
reported against other projects on Python 3.11). This runs torch's own launcher
(torch.distributed.run) with `Std.from_str` mapping the digit straight to the flag; the workers
themselves are plain `python3 -m sterling train` processes.
"""
import re
import sys


def _patch():
    from torch.distributed.elastic.multiprocessing import api

    std = api.Std

    def from_str(vm):
        if re.match(api._VALUE_REGEX, vm):
            return std(int(vm))
        if re.match(api._MAPPING_REGEX, vm):
            return {int(i): std(int(v)) for i, v in (m.split(":") for m in vm.split(","))}
        raise ValueError(f"{vm} does not match: <{api._VALUE_REGEX}> or <{api._MAPPING_REGEX}>")

    std.from_str = staticmethod(from_str)


def main(argv=None):
    _patch()
    from torch.distributed.run import main as torchrun_main

    torchrun_main(sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    main()
