site_name: ucav-jsb
site_description: Co-simulation of a damaged UCAV (JSBSim) with servo actuators and a servo-current control-surface failure detector
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Scenarios: scenarios.md
      - Outputs and scoring: outputs.md
      - Faults: faults.md
      - The detector:
          - Overview: detector/index.md
          - The paper's method: detector/paper.md
          - The robust method: detector/robust.md
          - Fault isolation: detector/isolation.md
          - Active probing: detector/probing.md
          - Air data: detector/airdata.md
          - Validation: detector/validation.md
          - Current against motion: detector/compare.md
      - The flight computer: reconfiguration.md
      - Sweeps and Dask: sweeps.md
      - Live mode: live.md
      - The rig bridge: rig.md
      - Performance: performance.md
      - Bring your own aircraft: aircraft.md
      - Importing a JSBSim aircraft: aircraft-import.md
      - Examples: examples.md
  - Results: results.md
  - Reference:
      - Commands: reference/cli.md
      - Scenario keys: reference/scenario-keys.md
      - Sweep keys: reference/sweep-keys.md
      - Python API: reference/api.md
  - Changelog: changelog.md
  - License: license.md

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

hooks:
  - docs/hooks.py

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - tables
  - toc:
      permalink: true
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
          paths: ["."]
          options:
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 2
            members_order: source
            docstring_style: numpy
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true

exclude_docs: |
  hooks.py
  detector/compare_table.md
  performance_profile.md
  detector/ablation_table.md
  reconfig_table.md
