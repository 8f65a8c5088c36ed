#!/usr/bin/env python3
"""forcelab's comparison report, the pipeline behind `make compare` (reports/pipeline/: its stages)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pipeline.main import main  # noqa: E402

if __name__ == "__main__":
    main()
