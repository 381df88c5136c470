"""The comparison table on the held-out test suite (README): python scripts/suite_comparison.py
[--config conf/comparison/test_suite.yaml] [--out DIR] [--into README.md:suite-comparison]"""

import sys

from rlsmc.reporting.suite_comparison import main

if __name__ == "__main__":
    sys.exit(main())
