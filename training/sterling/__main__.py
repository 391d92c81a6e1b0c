"""`/usr/bin/python3 -m sterling <command>`: see `--help`."""
import sys

from .cli import main

if __name__ == "__main__":  # not when multiprocessing's spawn re-imports the main module
    from .allocator import tune_allocator_for_inference

    tune_allocator_for_inference()  # every command: forwards reuse heap pages (sterling/allocator.py)
    sys.exit(main())
