"""MkDocs hooks of the documentation site (mkdocs.yml): pages made at build time from
what the repository already holds, so that nothing is written twice.

- index.md: the README;
- changelog.md: CHANGELOG.md;
- examples/*.ipynb: the example notebooks (rendered by mkdocs-jupyter);
- configuration.md: its marker replaced by the tables of every key, made from the
  configuration schema (`intrudem.config.reference_markdown`)."""
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]
MARKER = "<!-- every key: generated from intrudem.config.reference_markdown() -->"


def on_files(files, config):
    for uri, source in [("index.md", ROOT / "README.md"),
                        ("changelog.md", ROOT / "CHANGELOG.md")]:
        files.append(File.generated(config, uri, content=_site_links(source.read_text())))
    for notebook in sorted((ROOT / "examples").glob("*.ipynb")):
        files.append(File.generated(config, f"examples/{notebook.name}",
                                    abs_src_path=str(notebook)))
    return files


def on_page_markdown(markdown, page, config, files):
    if page.file.src_uri == "configuration.md":
        from intrudem.config import reference_markdown

        if MARKER not in markdown:
            raise ValueError(f"configuration.md: the marker {MARKER!r} is missing")
        markdown = markdown.replace(MARKER, reference_markdown())
    return markdown


def _site_links(text: str) -> str:
    """The README's and changelog's mentions of docs/NAME.md as links of the site."""
    import re

    return re.sub(r"(?<![\w/(\[])docs/([\w-]+)\.md", r"[docs/\1.md](\1.md)", text)
