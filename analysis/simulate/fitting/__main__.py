"""Command line: ``python -m analysis.simulate.fitting`` refits the motion templates."""

import sys

from analysis.simulate.fitting.fit_templates import main

if __name__ == "__main__":
    sys.exit(main())
