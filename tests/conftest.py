"""Test layout: unit/ (one module's behaviour), physics/ (analytic results and
conservation laws, tolerances stated), workflow/ (commands and files end to end),
regression/ (the golden run); data/ holds reference files. support.py holds the helpers
the modules share (`from support import SMALL, intrudem`)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))  # support.py, from any subfolder

# The longest test files first (measured; one file runs on one worker, --dist loadfile):
# started last, one of them would run alone at the end while the other worker idles.
LONGEST_FIRST = ["test_sweep.py", "test_intruders.py", "test_sweep_faults.py",
                 "test_run_folders.py", "test_notebooks.py", "test_piv_commands.py",
                 "test_experiment_commands.py", "test_wet.py", "test_packaging.py",
                 "test_conservation.py", "test_report.py"]


def pytest_collection_modifyitems(session, config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    order = {id(item): k for k, item in enumerate(items)}
    items.sort(key=lambda item: (rank.get(item.path.name, len(rank)), order[id(item)]))
