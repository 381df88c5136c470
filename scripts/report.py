"""Tables of runs: python scripts/report.py <multirun dir | run dirs ...> [--out DIR]"""

import sys

from rlsmc.reporting.report import main

if __name__ == "__main__":
    sys.exit(main())
