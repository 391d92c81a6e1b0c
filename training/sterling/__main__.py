"""`/usr/bin/python3 -m sterling <command>`: see `--help`."""
import sys

from .cli import main

if __name__ == "__main__":  # not when multiprocessing's spawn re-imports the main module
    from .jobs import start_process

    start_process()  # every command: malloc tuned for inference, OpenBLAS's pool held to one thread
    sys.exit(main())
