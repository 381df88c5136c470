"""A run's figures: python scripts/figures.py <run dir> [<run dir> ...] [key=value ...]"""

import sys

from rlsmc.reporting.figures import main

if __name__ == "__main__":
    sys.exit(main())
