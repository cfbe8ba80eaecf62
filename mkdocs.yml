site_name: robustctl
site_description: Design, simulate and stress-test robust nonlinear controllers (sliding mode, RISE, SR-SMC)
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/sphinx_roles.py
  - docs/hooks/api_check.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Getting started: index.md
  - Your own plant and law: components.md
  - Batches and Monte Carlo: batches.md
  - Sliding-mode toolbox: catalogue.md
  - Studies and your own scenarios: studies.md
  - Sweeps (local and Dask): sweeps.md
  - Robust tuning: tuning.md
  - Step API and C code: hardware.md
  - Gymnasium environments: gym.md
  - python-control interop: interop.md
  - Performance: performance.md
  - The engine, for maintainers: engine.md
  - The reproduction:
      - Chapter by chapter: reproduction.md
      - Sources and stand-ins: sources.md
  - API reference:
      - Engine, components, studies, sweeps, tuning, C: api.md
      - Sliding-mode toolbox: api-toolbox.md
      - Laws, plants and analysis: api-models.md
  - Names that moved: migration.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
