site_name: agonist
site_description: Passive, composable impedance control of torque-controlled robots, and the simulations that reproduce its papers
repo_name: agonist
docs_dir: docs
site_dir: build/site
use_directory_urls: false
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      primary: indigo

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [build/docs/python]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            heading_level: 2

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - User guide:
      - First arm: guide/first-arm.md
      - Choosing gains: guide/gains.md
      - Your own arm: guide/your-arm.md
      - FIC vs linear impedance: guide/fic-vs-linear.md
      - Superposition vs projection: guide/composition.md
      - Force feedback: guide/force-feedback.md
      - The stop button and the safe mode: guide/stop-and-hold.md
      - Keep-out and keep-in zones: guide/zones.md
      - Hand guiding: guide/hand-guiding.md
      - agonist studio, live in the browser: guide/studio.md
      - Simulation and faults: guide/simulation.md
      - On a real robot's loop: guide/real-robot.md
      - The reproduction app: guide/reproduce.md
      - The parts: guide/parts.md
      - Benchmarks: guide/benchmarks.md
  - Theory: theory.md
  - Results:
      - Overview: results.md
      - "The fault suite":
          - what it shows: faults.md
          - on the LWR 4+: results/faults.md
          - on the Panda: results/faults-panda.md
      - "Paper 000: figure-of-8 and line":
          - figure8: results/figure8.md
          - figure8-obstacle: results/figure8-obstacle.md
          - line: results/line.md
          - line-pushes: results/line-pushes.md
          - figure8-hardware: results/figure8-hardware.md
      - "Paper 001: rotary bench":
          - rotary: results/rotary.md
          - rotary-welded: results/rotary-welded.md
          - rotary-contact: results/rotary-contact.md
          - rotary-switch: results/rotary-switch.md
          - rotary-case: results/rotary-case.md
      - "Paper 002: crank and planar arm":
          - crank: results/crank.md
          - planar: results/planar.md
      - "Beyond the papers":
          - any arm: results/any-arm.md
          - singularity: results/singularity.md
          - model-error: results/model-error.md
          - zones: results/zones.md
          - "figure8-franka (libfranka)": results/figure8-franka.md
          - teach (hand guiding): results/teach.md
      - "Any arm, designed gains":
          - Franka Panda: results/figure8-hardware-panda-designed.md
          - UR5: results/figure8-hardware-ur5-designed.md
          - KUKA iiwa 7: results/figure8-hardware-kuka_iiwa7-designed.md
          - KUKA iiwa 14: results/figure8-hardware-kuka_iiwa14-designed.md
          - KUKA LWR 4+: results/figure8-hardware-designed.md
  - API reference:
      - "Python: core (compiled)": api/python/core.md
      - "Python: model and control": api/python/control.md
      - "Python: planning": api/python/planning.md
      - "Python: simulation": api/python/sim.md
      - "Python: the reproduction app": api/python/app.md
      - "C++":
          - api/cpp/index.md
          - "agonist.hpp": api/cpp/agonist.md
          - "profile.hpp": api/cpp/profile.md
          - "band_table.hpp": api/cpp/band_table.md
          - "fic.hpp": api/cpp/fic.md
          - "impedance.hpp": api/cpp/impedance.md
          - "pose.hpp": api/cpp/pose.md
          - "projection.hpp": api/cpp/projection.md
          - "damped_projection.hpp": api/cpp/damped_projection.md
          - "haptic.hpp": api/cpp/haptic.md
          - "sampled_data.hpp": api/cpp/sampled_data.md
          - "governor.hpp": api/cpp/governor.md
          - "zone.hpp": api/cpp/zone.md
          - "admittance.hpp": api/cpp/admittance.md
          - "output_stage.hpp": api/cpp/output_stage.md
          - "fault.hpp": api/cpp/fault.md
          - "errors.hpp": api/cpp/errors.md
          - "validation.hpp": api/cpp/validation.md
          - "version.hpp": api/cpp/version.md
          - "arm/robot_model.hpp": api/cpp/arm/robot_model.md
          - "arm/tasks.hpp": api/cpp/arm/tasks.md
          - "arm/external_task.hpp": api/cpp/arm/external_task.md
          - "arm/compositions.hpp": api/cpp/arm/compositions.md
          - "arm/cartesian_impedance.hpp": api/cpp/arm/cartesian_impedance.md
          - "arm/controller.hpp": api/cpp/arm/controller.md
          - "arm/joint_limit_barrier.hpp": api/cpp/arm/joint_limit_barrier.md
          - "arm/zones.hpp": api/cpp/arm/zones.md
          - "arm/force_observer.hpp": api/cpp/arm/force_observer.md
          - "planning/posture.hpp": api/cpp/planning/posture.md
