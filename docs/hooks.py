"""MkDocs hooks of the documentation site (mkdocs.yml): pages made at build time from
what the repository already holds, so that nothing is written twice (the notebooks
come in through the link docs/examples -> ../examples, rendered by mkdocs-jupyter).

- index.md: the README;
- changelog.md: CHANGELOG.md;
- configuration.md: its marker replaced by the tables of every key, made from the
  configuration schema (`intrudem.config.reference_markdown`)."""
import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]
PAGES = {"index.md": ROOT / "README.md", "changelog.md": ROOT / "CHANGELOG.md"}
MARKER = "<!-- every key: generated from intrudem.config.reference_markdown() -->"


def on_files(files, config):
    for uri, source in PAGES.items():
        files.append(File.generated(config, uri, abs_src_path=str(source)))
    return files


def on_page_markdown(markdown, page, config, files):
    if page.file.src_uri in PAGES:
        markdown = _site_links(markdown)
    if page.file.src_uri == "configuration.md":
        from intrudem.config import reference_markdown

        if MARKER not in markdown:
            raise ValueError(f"configuration.md: the marker {MARKER!r} is missing")
        markdown = markdown.replace(MARKER, reference_markdown())
    return markdown


def _site_links(text: str) -> str:
    """The README's and changelog's mentions of docs/NAME.md as links of the site."""
    return re.sub(r"(?<![\w/(\[])docs/([\w-]+)\.md", r"[docs/\1.md](\1.md)", text)
