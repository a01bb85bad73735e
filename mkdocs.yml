# The manual: `make docs` builds docs/ into site/ (mkdocs with the material theme), the API
# reference (docs/api.md) from the docstrings of excit_cli (mkdocstrings, Google style).
site_name: excit
docs_dir: docs
site_dir: site
theme:
  name: material
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_root_heading: true
            show_root_full_path: false
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 3
nav:
  - The commands: manual.md
  - To the robot and back: robots.md
  - Python API: python-api.md
  - Files and units: files.md
  - Exit codes: exit-codes.md
  - Performance: performance.md
  - Development: development.md
  - Design notes: design.md
  - API reference: api.md
