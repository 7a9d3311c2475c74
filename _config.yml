# Jupyter Book 1.x configuration; the book is built from the repository root:
#   python book/build.py          (incremental, -W -n --keep-going)
#   python book/build.py --clean  (from scratch)
title: "Homogeneous Coordinates and the Projective Camera"
author: "The course team"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns:
  - .venv
  - .git
  - .ci
  - .pytest_cache
  - .ruff_cache
  - .hypothesis
  - "**/.pytest_cache"
  - "**/.ipynb_checkpoints"
  - _build
  - lib
  - tests
  - autograder
  - exercises
  - "*.egg-info"
  - README.md
  - ARCHITECTURE.md
  - "**.ipynb_checkpoints"
  - Thumbs.db
  - .DS_Store

execute:
  execute_notebooks: cache
  cache: _build/.jupyter_cache
  timeout: 600
  allow_errors: false
  raise_on_error: true
  stderr_output: show

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - dollarmath
    - substitution
  myst_url_schemes: [mailto, http, https]
  myst_dmath_double_inline: true

html:
  favicon: ""
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  baseurl: ""
  analytics:
    google_analytics_id: ""
  comments:
    hypothesis: false
    utterances: false

# The course is built as HTML only: Jupyter Book's LaTeX extension, which declares no
# parallel safety (book/build.py --jobs), is left out.
latex:
  use_jupyterbook_latex: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

repository:
  url: ""
  path_to_book: ""
  branch: main

sphinx:
  extra_extensions:
    - sphinx-mathjax-offline
    - sphinx_exercise
    - sphinx_proof
    - sphinx_togglebutton
  local_extensions:
    course_links: book/_ext
    plotly_offline: book/_ext
    page_loading: book/_ext
    parallel_build: book/_ext
  config:
    # The full extension list, replacing Jupyter Book's default: sphinx_thebe (which
    # would load thebe from unpkg.com on demand, and declares its config twice) and
    # sphinx.ext.intersphinx (remote inventories) are left out.
    extensions:
      - sphinx_togglebutton
      - sphinx_copybutton
      - myst_nb
      - jupyter_book
      - sphinx_comments  # kept: Jupyter Book sets comments_config; both comment services are off
      - sphinx_external_toc
      - sphinx_design
      - sphinx_book_theme
      - sphinx-mathjax-offline
      - sphinx_exercise
      - sphinx_proof
      - course_links
      - plotly_offline  # serves plotly.js from _static on the pages with an interactive figure
      - page_loading  # text first, then math: head scripts deferred, MathJax and icons late
      - parallel_build  # for book/build.py --jobs: two extensions declared safe, prf's merge
    # MathJax 3 is served from _static/mathjax (copied there by sphinx-mathjax-offline, whose
    # setup() overwrites mathjax_path with mathjax/tex-chtml.js: page_loading sets it from
    # course_mathjax_path). The -full bundle has every TeX extension built in: ten chapters use
    # \boldsymbol, which tex-chtml.js fetches in the middle of typesetting (the theme's late
    # scripts then run in that gap); noerrors, which only the full bundle turns on, is turned
    # off again (a TeX error stays a visible error).
    course_mathjax_path: mathjax/tex-chtml-full.js
    mathjax3_config:
      tex:
        packages: {"[-]": [noerrors]}
    html_theme_options:
      # Replaces the options Jupyter Book would generate: no launch, repository or
      # download-source buttons, nothing that reaches out of the site.
      use_download_button: false
      use_fullscreen_button: true
      use_repository_button: false
      use_edit_page_button: false
      use_issues_button: false
      use_source_button: false
      launch_buttons: {}
      home_page_in_toc: true
      show_navbar_depth: 1
      navigation_with_keys: false
      icon_links: []
      search_bar_text: "Search this book..."

    # Accessibility fixes (issue 21, item 11): theme components overridden in book/_templates,
    # CSS and JS in book/_static; tests/test_book_accessibility.py checks every page with axe-core.
    templates_path: [book/_templates]
    html_static_path: [book/_static]
    html_css_files: [course-a11y.css]
    html_js_files: [course-a11y.js]
    html_context:
      default_mode: light  # pydata-sphinx-theme logs a console error when it is empty
    html_show_sourcelink: false
    html_copy_source: false
    numfig: true
    nitpicky: true
    suppress_warnings: []
    myst_heading_anchors: 3
    nb_execution_show_tb: true
    # One output block per run of prints: how many stream messages a cell's prints arrive in
    # depends on timing, so a page would otherwise differ from one build to the next.
    nb_merge_streams: true
    # Markdown produced by code cells (the errata appendix) is parsed as MyST, with math
    nb_render_markdown_format: myst
