# Publish the course book on GitHub Pages (the Jupyter Book convention: build, upload, deploy).
# The build is `make book`, the same as `make site` without serving: the release of the problem
# sets, stamped with the book's public address, then python book/build.py. The address is the
# Pages site's (configure-pages' base_url), given once as COURSE_BOOK_URL, which overrides
# c.Course.book_url of exercises/nbgrader_config.py for this release, so the released
# notebooks' "Read:" links land in the published book.
name: Publish the book

on:
  push:
    branches: [main]
  workflow_dispatch:

permissions:
  contents: read
  pages: write
  id-token: write

concurrency:
  group: pages
  cancel-in-progress: false

jobs:
  build:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - id: pages
        uses: actions/configure-pages@v5
      - name: Build the book (make book, as make site does before serving)
        env:
          COURSE_BOOK_URL: ${{ steps.pages.outputs.base_url }}/
        run: make book
      - uses: actions/upload-pages-artifact@v3
        with:
          path: _build/html

  deploy:
    needs: build
    runs-on: ubuntu-latest
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v4
