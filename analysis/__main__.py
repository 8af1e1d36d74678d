"""``python -m analysis``: the command line of :mod:`analysis.cli` (also installed as ``imu-calib``)."""

import sys

from analysis.cli import main

if __name__ == "__main__":
    sys.exit(main(prog="python -m analysis"))
