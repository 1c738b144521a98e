site_name: shipcast
site_description: Real-time estimation and prediction of ship motions with Kalman filters, scored on a MuJoCo physics testbench
repo_url: ""
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  gen/
hooks:
  - docs/gen/hooks.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            # shipcast's docstrings are numpy-style where they have sections and free text elsewhere: a
            # section-like word in free text ("Returns") is not a parameter to warn about
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            heading_level: 3
extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Tutorial:
      - tutorial/index.md
      - 1. Install and the default run: tutorial/install.md
      - 2. Your own vessel: tutorial/vessel.md
      - 3. Your own estimator: tutorial/estimator.md
      - 4. Your own log: tutorial/log.md
  - How-to guides:
      - Write and check a scenario: howto/scenarios.md
      - Gate accuracy in CI: howto/gates.md
      - Compare estimators and sweep: howto/compare-sweep.md
      - Replay or stream a log: howto/replay-stream.md
      - How far ahead can my ship's motion be predicted?: howto/how-far-ahead.md
      - Use a vessel database: howto/vessel-databases.md
      - Render figures, recordings and video: howto/rendering.md
  - Reference:
      - Command line: reference/cli.md
      - Scenario file: reference/scenario.md
      - Run outputs: reference/outputs.md
      - Python API (shipcast): reference/api.md
      - Python API (shipcast.estimation): reference/api-estimation.md
      - Python API (shipcast.vessel): reference/api-vessel.md
  - Explanation:
      - The method: explanation/method.md
      - The truth: explanation/truth.md
      - Units and conventions: explanation/units.md
      - Consistency (NEES, NIS): explanation/consistency.md
      - Vessel database checks: validation_vessel.md
      - Validation evidence: validation.md
      - Architecture: architecture.md
