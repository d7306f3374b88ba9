"""Lab tests run from a checkout: ``python -m pytest lab/tests`` (not in CI).

The lab's modules (``lab/*.py``) and this checkout's ``src`` go on the path,
so the tests import ``retime``, ``feasibility`` and the footfall next to them.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
for folder in (ROOT / "src", ROOT / "lab"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
