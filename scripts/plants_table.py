"""The plant table of `make plants`: python scripts/plants_table.py docs/results/plants"""

import sys

from rlsmc.reporting.plants_table import main

if __name__ == "__main__":
    sys.exit(main())
