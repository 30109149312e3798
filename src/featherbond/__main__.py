"""``python -m featherbond``: the same command line as ``featherbond``."""

import sys

from featherbond.cli import main

if __name__ == "__main__":
    sys.exit(main())
