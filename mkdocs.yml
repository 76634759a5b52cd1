# The documentation site: `mkdocs build --strict` (tests/check.sh's docs stage) writes it to
# target/site; `mkdocs serve` shows it while editing. The pages are docs/*.md and the README
# (tools/mkdocs_hooks.py); the API reference reads the package and its type stubs.
site_name: uamgpr
site_description: GPR-compensated attitude autopilot for an octa-rotor air taxi
docs_dir: docs
site_dir: target/site
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - tools/mkdocs_hooks.py
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [python]
          options:
            show_source: false
            docstring_style: sphinx
            show_root_heading: true
            members_order: source
            # Public members only: no __doc__, __module__ or comparison dunders.
            filters: ["!^_"]
nav:
  - Home: index.md
  - Front page: readme.md
  - Getting started, the API and the command line: tour.md
  - Reproducing the paper, estimators and learning: learning.md
  - The survey: survey.md
  - Flight conditions: flight-conditions.md
  - Monte Carlo campaigns: campaigns.md
  - On a flight computer: flight-computer.md
  - In other tools:
      - An FMU for Simulink and Modelica: fmu.md
      - ULog files and HTML reports: reports.md
      - A Gymnasium environment: gym.md
  - Parameters and their sources: parameters.md
  - Benchmarks: benchmarks.md
  - Checks: checks.md
  - API reference:
      - api/index.md
      - The autopilot and its estimators: api/autopilot.md
      - Flight conditions: api/conditions.md
      - Gaussian processes: api/gp.md
      - Campaigns: api/campaigns.md
      - Other tools: api/interop.md
      - Errors: api/errors.md
  - Changelog: changelog.md
validation:
  omitted_files: info
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
