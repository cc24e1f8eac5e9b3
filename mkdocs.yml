# The documentation site: `mkdocs build --strict` (docs/architecture.md, "Documentation").
# The pages are docs/*.md; the home page is the README and the configuration keys come
# from the schema (docs/hooks.py adds both at build time); the notebooks are examples/
# (docs/examples is a link to it).
site_name: intrudem
site_description: 2D DEM of an intruder pulled through a granular bed, and its analysis
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks.py
  benchmarks/
  convergence/archive/
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false
      include_source: true
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
nav:
  - Home: index.md
  - Examples:
      - A first pull-off: examples/01_first_pulloff.ipynb
      - Coarse graining: examples/02_coarse_graining.ipynb
      - PIV against coarse graining: examples/03_piv.ipynb
      - A sweep and its ensemble: examples/04_sweep_ensemble.ipynb
      - A turning blade: examples/05_turning_blade.ipynb
      - An experiment beside a run: examples/06_synthetic_experiment.ipynb
  - The model: model.md
  - Running:
      - Configuration: configuration.md
      - The workflow API: workflow.md
      - File formats: file-format.md
      - Sweeps and ensembles: ensembles.md
  - Analysis:
      - Analysis and report: analysis.md
      - Coarse graining: coarse-graining.md
      - PIV: piv.md
      - Experiments: experiments.md
      - "Synthetic experiments: what is recovered": experiments/recovery.md
  - Beyond the study:
      - Intruders of any shape: bodies.md
      - Wet beds: cohesion.md
  - Validation and speed:
      - Validation: validation.md
      - Performance: performance.md
  - API reference:
      - api/index.md
      - api/engine.md
      - api/runs.md
      - api/analysis.md
      - api/fields.md
      - api/study.md
  - Architecture: architecture.md
  - Changelog: changelog.md
