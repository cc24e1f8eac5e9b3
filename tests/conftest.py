"""Test layout: unit/ (one module's behaviour), physics/ (analytic results and
conservation laws, tolerances stated), workflow/ (commands and files end to end),
regression/ (the golden run); data/ holds reference files. support.py holds the helpers
the modules share (`from support import SMALL, intrudem`)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))  # support.py, from any subfolder
