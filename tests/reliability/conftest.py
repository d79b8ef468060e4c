"""The reliability tests share valid input files written by ``reliability_inputs``."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
