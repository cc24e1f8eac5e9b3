"""The version and git commit that every file and page records."""
import importlib.util
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from intrudem import __version__
from intrudem.version import git_commit

ROOT = Path(__file__).resolve().parents[2]


def test_version_is_the_changelogs_latest():
    text = (ROOT / "CHANGELOG.md").read_text()
    released = re.findall(r"^## \[(\d+\.\d+\.\d+)\]", text, flags=re.M)
    assert released[0] == __version__


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(),
                    reason="not a git checkout")
def test_the_commit_of_this_checkout():
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"],
                          capture_output=True, text=True).stdout.strip()
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", git_commit())
    assert git_commit().split("+")[0] == head


@pytest.mark.skipif(shutil.which("git") is None, reason="no git")
def test_an_installation_inside_another_repository_says_unknown(tmp_path):
    """A package installed into a venv that lies in some other git repository must not
    take that repository's commit for its own."""
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    subprocess.run(["git", "-C", str(tmp_path), "-c", "user.name=t", "-c",
                    "user.email=t@example.org", "commit", "-q", "--allow-empty", "-m", "x"],
                   check=True)
    site = tmp_path / "venv" / "site-packages" / "intrudem"
    site.mkdir(parents=True)
    shutil.copy(ROOT / "src" / "intrudem" / "version.py", site / "version.py")
    spec = importlib.util.spec_from_file_location("copied_version", site / "version.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.git_commit() == "unknown"
