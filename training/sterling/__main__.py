"""`/usr/bin/python3 -m sterling <command>`: see `--help`."""
import sys

from .cli import main

sys.exit(main())
