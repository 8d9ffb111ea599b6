site_name: F-16 TSMC SITL
site_description: A MAVLink software-in-the-loop system for a terminal sliding mode attitude controller on the Stevens & Lewis nonlinear F-16
docs_dir: docs
strict: true
theme:
  name: material
  font: false  # no web fonts: the site reaches no network when it is read
  features:
    - navigation.sections
    - content.code.copy
  palette:
    scheme: default
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Running and commanding the pair: using.md
  - Link security: link-security.md
  - Robustness: robustness.md
  - What a run folder holds: run-folder.md
  - Regression tests from logs: regression-tests.md
  - Linear analysis: linear-analysis.md
  - Campaigns: campaigns.md
  - Results against the paper: results.md
  - Speed: speed.md
  - Configuration: configuration.md
  - "Architecture: the walk of a frame": architecture.md
not_in_nav: |
  campaigns/*/summary.md
