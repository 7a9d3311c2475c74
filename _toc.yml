format: jb-book
root: book/intro
chapters:
  - file: book/homogeneous_coordinates
