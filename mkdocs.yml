# The documentation site: `mkdocs build --strict` (run by the test suite, so a broken link,
# anchor or API reference fails it); `mkdocs serve` to read it locally.
site_name: ltl2pddl
site_description: Learn a world's operators, export PDDL, and plan for LTL instructions.
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - content.code.copy
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
not_in_nav: |
  experiments/summary.md
  experiments/counterexample_local/summary.md
  experiments/twin_rates/twin_rates.md
  experiments/blocks_local/summary.md
  adapt/adapt.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            show_root_heading: true
            members_order: source
nav:
  - Home: index.md
  - Set-up: setup.md
  - Command line: command-line.md
  - Reliability and exit codes: reliability.md
  - Your own data: traces.md
  - Your own PDDL: pddl.md
  - Learning while acting: adaptation.md
  - Python API: python-api.md
  - The learner: learner.md
  - LTL and the product encodings: ltl.md
  - Planners and value iteration: planners.md
  - Learning benchmark: learning-benchmark.md
  - Domains:
      - Room's controllers: room.md
      - Blocks in PyBullet: blocks.md
      - Reacher in PyBullet: reacher.md
  - The paper's experiments: experiments.md
  - Ray: ray.md
  - Layout: layout.md
  - API reference:
      - Symbols, rules, models: api/core.md
      - Data and trace files: api/data.md
      - LTL: api/ltl.md
      - Compilation and planning: api/planning.md
      - Execution: api/execution.md
      - Learners: api/learners.md
      - Worlds: api/worlds.md
