"""What a user installs and reads: the wheel carries the package's templates and data
files, and the documentation site builds in strict mode (a broken link, a missing page
or an unresolved API reference fails) with its API reference and the configuration keys
made from the schema."""
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_the_wheel_holds_templates_and_data(tmp_path):
    pytest.importorskip("build", reason="the 'build' package is not installed")
    r = subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation",
                        "--outdir", str(tmp_path), str(ROOT)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    wheel, = tmp_path.glob("intrudem-*.whl")
    from intrudem import __version__

    assert wheel.name.startswith(f"intrudem-{__version__}-")
    names = set(zipfile.ZipFile(wheel).namelist())
    package = ROOT / "src" / "intrudem"
    for pattern in ("templates/*.html.j2", "data/*.json", "data/*.toml"):
        shipped = sorted(p.relative_to(package.parent).as_posix()
                         for p in package.glob(pattern))
        assert shipped, pattern
        assert set(shipped) <= names, set(shipped) - names
    assert "intrudem/kernels/step.py" in names
    assert not any(n.startswith(("tests/", "benchmarks/", "docs/")) for n in names)


def test_the_documentation_site_builds(tmp_path):
    pytest.importorskip("mkdocs", reason="the 'docs' extra is not installed")
    site = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                        str(site), "--config-file", str(ROOT / "mkdocs.yml")],
                       capture_output=True, text=True, timeout=600, cwd=ROOT,
                       env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"})
    assert r.returncode == 0, r.stderr[-3000:]
    api = (site / "api" / "engine" / "index.html").read_text()
    assert "intrudem.engine.simulation.Simulation" in api and "set_bridges" in api
    keys = (site / "configuration" / "index.html").read_text()
    assert "<code>bond_number</code>" in keys and "every key: generated" not in keys
    for notebook in sorted((ROOT / "examples").glob("*.ipynb")):
        assert (site / "examples" / notebook.stem / "index.html").is_file(), notebook.name
    assert "intrudem sweep" in (site / "index.html").read_text()  # the README
