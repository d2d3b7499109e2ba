site_name: rmp-centroids
site_description: Riemannian Motion Policies on Pinocchio and MuJoCo, composed as policy centroids
docs_dir: docs
strict: true
validation:  # every broken link, anchor or page left out of the navigation fails the strict build
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
exclude_docs: |
  /hooks/

theme:
  name: material
  font: false  # system fonts: nothing is fetched from a font service
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      accent: indigo

hooks:
  - docs/hooks/api_pages.py
  - docs/hooks/cli_page.py
  - docs/hooks/mathjax.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false  # types live in the signatures
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.details

extra_css:
  - stylesheets/extra.css

extra_javascript:
  - javascripts/mathjax-config.js
  - javascripts/mathjax/tex-svg.js

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - Task maps, leaves, flows, resolvers: concepts.md
      - Resolvers as policy centroids: centroids.md
  - Tutorials:
      - A leaf of your own: tutorials/custom-leaf.md
      - The RMP tree: tutorials/tree.md
      - Stochastic leaves: tutorials/stochastic-leaf.md
      - Robots and your own: tutorials/robots.md
      - Scenario files: tutorials/scenario-files.md
      - Meshes, point clouds, cameras: tutorials/obstacles.md
      - Suites and results tables: tutorials/suites.md
      - Sweeps on Ray: tutorials/ray.md
      - Gain tuning and configuration: tutorials/tuning.md
      - The robot loop: tutorials/robot-loop.md
  - Gallery: gallery/index.md
  - Reference:
      - Command line: reference/cli.md
      - API:
          - rmp: reference/api/rmp.md
          - rmp.leaves: reference/api/rmp.leaves.md
          - rmp.maps: reference/api/rmp.maps.md
          - rmp.resolvers: reference/api/rmp.resolvers.md
          - rmp.centroids: reference/api/rmp.centroids.md
          - rmp.geometry: reference/api/rmp.geometry.md
          - robots: reference/api/robots.md
          - scenarios: reference/api/scenarios.md
          - viz: reference/api/viz.md
      - Speed: speed.md
      - Soak and fault tables: soak.md
