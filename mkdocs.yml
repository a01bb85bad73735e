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
  - Manual: manual.md
  - Design notes: design.md
  - API reference: api.md
