site_name: dexter_drake
site_description: Conditioning-based control for any Drake robot, and Hart & Grupen's Dexter reproduced
docs_dir: docs
site_dir: build/site
strict: true
nav:
  - Home: index.md
  - Command line: cli.md
  - Scenarios: scenario.md
  - Tutorial: tutorial.md
  - Any robot: any_robot.md
  - Results: results.md
  - Sweep and workspace: sweep.md
  - Grasp map: grasp_map.md
  - Plant settings: plant_settings.md
  - Fusion: fusion.md
  - Benchmarks: benchmarks.md
  - Reader test sets: reader_sets.md
  - Deviations: deviations.md
  - Design: design.md
  - Models: models.md
  - API reference:
      - Control basis: api/control.md
      - Perception: api/perception.md
      - Estimation: api/estimation.md
      - Robot models: api/robots.md
      - Dexter: api/dexter.md
      - Phases: api/phases.md
      - Experiments: api/experiments.md
      - Application: api/app.md
not_in_nav: |
  failure_reasons.md
  grasp_map/grasp_map.md
  grasp_map/*/grasp_map.md
  plant_settings/plant_settings.md
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  not_found: warn
  anchors: warn  # a link to a heading that does not exist fails the strict build
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: google
            docstring_options:
              # Annotations are in the signatures where they exist; an untyped argument is fine.
              warn_missing_types: false
              ignore_init_summary: true
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: false
            show_signature_annotations: true
            separate_signature: true
            line_length: 100
            docstring_section_style: table
            show_labels: true
            heading_level: 2
