"""Learning curves over seeds: python scripts/curves.py <multirun dir | run dirs ...> [--out PNG]"""

import sys

from rlsmc.reporting.learning_curves import main

if __name__ == "__main__":
    sys.exit(main())
