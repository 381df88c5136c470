"""Print the per-seed results table of a training multirun: python scripts/results_table.py DIR"""

import sys

from rlsmc.reporting.seed_table import seed_table

if __name__ == "__main__":
    for folder in sys.argv[1:]:
        print(f"### {folder}\n\n{seed_table(folder)}")
