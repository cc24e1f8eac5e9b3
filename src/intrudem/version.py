"""The version of intrudem and the git commit of its source, recorded in every file it
writes."""
from functools import cache
from pathlib import Path
import subprocess

__version__ = "0.3.0"


@cache
def git_commit() -> str:
    """The commit of the source tree this package runs from ('<40 hex digits>', with
    '+dirty' when tracked files differ from it), or 'unknown' outside a git checkout (an
    installed wheel: its version then names the code)."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "--show-toplevel",
                               "HEAD"], capture_output=True, text=True, timeout=10)
        top, _, commit = head.stdout.strip().partition("\n")
        # this source tree's own repository, not one that happens to hold an installation
        if head.returncode or Path(top).resolve() / "src" / "intrudem" != here:
            return "unknown"
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain",
                                "--untracked-files=no", "--", "."],
                               capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):  # no git on the machine
        return "unknown"
    return commit + ("+dirty" if dirty.stdout.strip() else "")
