# Table of contents; only these files are built (only_build_toc_files: true).
format: jb-book
root: book/intro
parts:
  - caption: For students
    chapters:
      - file: book/students
  - caption: Homogeneous coordinates
    numbered: true
    chapters:
      - file: book/homogeneous_coordinates
      - file: book/transformations
      - file: book/transformation_hierarchy
      - file: book/points_at_infinity
  - caption: The camera
    numbered: true
    chapters:
      - file: book/rotations
      - file: book/extrinsics
      - file: book/projection_matrix
      - file: book/intrinsics
      - file: book/finite_camera
      - file: book/camera_anatomy
      - file: book/conventions
      - file: book/opengl_conventions
      - file: book/lines_vanishing
      - file: book/camera_models
      - file: book/calibration
      - file: book/calibration_practice
  - caption: Two cameras and the canonical camera
    numbered: true
    chapters:
      - file: book/two_cameras
      - file: book/canonical_camera
      - file: book/homographies
      - file: book/epipolar_geometry
  - caption: Appendix
    chapters:
      - file: book/errata
