# The guide: mkdocs build --strict (tests/test_docs.py), or mkdocs serve to read it at http://127.0.0.1:8000
site_name: SSS - Soft Skeleton Solver
site_description: The skeletal curve of soft bodies (worms, fish larvae, arms) from video, with no training and no clicks
docs_dir: docs
site_dir: site
exclude_docs: |
  gen_reference.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - How-to:
      - Skeletonize a video: howto/command-line.md
      - Your own video in the workflow: howto/own-video.md
      - Many videos and a sample sheet: howto/many-videos.md
      - Several animals: howto/several-animals.md
      - Faint tails and larvae: howto/faint-tails.md
      - Corrections and review: howto/corrections.md
      - Exports (DeepLabCut, SLEAP, NWB, movement): howto/exports.md
      - On a cluster: howto/cluster.md
      - From Python: howto/python.md
  - Reference:
      - Command line: reference/cli.md
      - Configuration: reference/config.md
      - Quality flags: reference/flags.md
      - File formats: formats.md
      - The workflow's cases: reference/workflow.md
      - Dependencies: reference/dependencies.md
      - Tests: reference/tests.md
  - Explanation:
      - The paper's method: explanation/method.md
      - Beyond the paper: explanation/beyond.md
      - Architecture and layout: architecture.md
      - Analyses of the paper: analysis.md
      - Two cameras: stereo.md
      - The soft arm's physics: soft_arm_physics.md
      - Where to put the sensors: placement.md
      - The paper's own recordings: paper_cases.md
      - Benchmarks: benchmarks.md
      - Robustness grid: robustness.md
