site_name: jaxsusp
site_description: Design-space explorer for passive air suspensions (quarter car with reservoir and orifice), in JAX
repo_name: jaxsusp
docs_dir: docs
# Build into a folder outside the repository (or pass --site-dir): mkdocs build --strict --site-dir /tmp/jaxsusp-site
site_dir: site

theme:
  name: material
  # Offline-safe: no web fonts, no external scripts.
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      primary: blue grey
      accent: deep orange

# Maths: pymdownx.arithmatex (generic) leaves \( \) and \[ \] for KaTeX, which
# docs/hooks/katex_assets.py copies into the site from the installed Panel (no network).
hooks:
  - docs/hooks/katex_assets.py
extra_css:
  - assets/katex/katex.min.css
  - stylesheets/extra.css
extra_javascript:
  - assets/katex/katex.min.js
  - javascripts/katex-render.js
exclude_docs: |
  hooks/

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - def_list
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: false
  - pymdownx.inlinehilite
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_root_toc_entry: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            members_order: source
            heading_level: 2
            filters: ["!^_"]

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Design your suspension: design.md
  - The model: model.md
  - Studies:
      - Sweeps: sweeps.md
      - Optimisation: optimisation.md
      - Nonlinear model: nonlinear.md
      - Roads and comfort: roads.md
      - Figures: figures.md
  - API reference:
      - Overview: api.md
      - jaxsusp.model: api-model.md
      - jaxsusp.criteria: api-criteria.md
      - jaxsusp.nonlinear: api-nonlinear.md
      - jaxsusp.optimise: api-optimise.md
      - jaxsusp.sweeps: api-sweeps.md
      - jaxsusp.views: api-views.md
      - jaxsusp.cli: api-cli.md
  - Changelog: changelog.md
