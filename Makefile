# The course's two entry points are `make site` and `make test` (see README.md).
# Everything else here is a step those two need; each step installs what it uses.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(abspath $(VENV))/bin
PORT   ?= 8000
ASSIGNMENTS := $(basename $(notdir $(wildcard exercises/authoring/*.md)))

# nbgrader shells out to `alembic`, so the environment's bin/ must be on PATH.
export PATH := $(BIN):$(PATH)

.PHONY: site port-free test test-fast setup chromium bwrap postgres browser-deps release book book-clean lint pytest bench clean

$(VENV)/.installed: pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[course,cluster,test]'
	touch $@

setup: $(VENV)/.installed

# The browser tests use Debian's Chromium; Playwright's own browser download does not work offline.
chromium:
	@test -x /usr/bin/chromium || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null)

# The grader's jails are bubblewrap sandboxes (Debian's bubblewrap, /usr/bin/bwrap).
# Its seccomp filter is built by the system's libseccomp (through pyseccomp).
bwrap:
	@test -x /usr/bin/bwrap && dpkg -s libseccomp2 >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq bubblewrap libseccomp2 >/dev/null)

# The gradebook tests start a throwaway PostgreSQL server (Debian's postgresql: initdb, pg_ctl).
postgres:
	@ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >/dev/null)
	@# the Dask TLS test makes its throwaway CA with the openssl command line
	@test -x /usr/bin/openssl || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq openssl >/dev/null)

# Student versions of every assignment: the book links each chapter to its download. Their
# "Read:" links start with the book's address, c.Course.book_url in exercises/nbgrader_config.py
# (what `make site` serves); `make site PORT=N` serves the book elsewhere, so its release says so.
ifeq ($(origin PORT),command line)
release: export COURSE_BOOK_URL := http://127.0.0.1:$(PORT)/
endif
release: setup
	$(BIN)/python exercises/build_source.py --generated
	cd exercises && for a in $(ASSIGNMENTS); do \
	  nbgrader generate_assignment "$$a" --force --log-level=WARN || exit 1; done
	$(BIN)/python exercises/build_source.py --stamp-release

book: release
	$(BIN)/python book/build.py

book-clean: release
	$(BIN)/python book/build.py --clean

# A second server on the same port would end in a traceback: say so, and how to pick another,
# before the build (which takes a minute), not after it.
port-free:
	@$(PYTHON) -c "import socket, sys; sys.exit(socket.socket().connect_ex(('127.0.0.1', $(PORT))) == 0)" \
	  || { echo "make site: port $(PORT) is already in use (is the site already being served?); try: make site PORT=$$(( $(PORT) + 1 ))" >&2; exit 1; }

site: port-free book
	@echo "Serving the course at http://127.0.0.1:$(PORT)/ (Ctrl-C to stop; PORT=N for another port)"
	$(BIN)/python -m http.server $(PORT) --bind 127.0.0.1 --directory _build/html

lint: setup
	$(BIN)/ruff check .

# axe-core for the accessibility test, pinned in tests/browser/package.json (npm ci: offline after)
browser-deps: tests/browser/node_modules/.package-lock.json
tests/browser/node_modules/.package-lock.json: tests/browser/package.json tests/browser/package-lock.json
	npm ci --prefix tests/browser --no-audit --no-fund --loglevel=error

# One BLAS thread per process where the cores are shared out already (xdist's workers, the
# book's kernels, the jails): OpenBLAS's own threads then only wait for each other; on this
# 2-core machine under load a small SVD took 100 times as long with them.
pytest test-fast book book-clean: export OPENBLAS_NUM_THREADS := 1
pytest test-fast book book-clean: export OMP_NUM_THREADS := 1

# The suite runs on every core (pytest-xdist). --dist loadgroup keeps a file whose tests share a
# fixture of their own on one worker (tests/conftest.py marks them); the rest spread freely.
PYTEST_WORKERS ?= auto
PYTEST_XDIST = -n $(PYTEST_WORKERS) --dist loadgroup

pytest: setup chromium bwrap postgres browser-deps
	$(BIN)/python -m pytest $(PYTEST_XDIST)

# The library and the course (exercises, checker, nbgrader) without the site, jails or servers:
# what to run after a change to lib/ or exercises/.
test-fast: setup
	$(BIN)/python -m pytest $(PYTEST_XDIST) -m "lib or course"

test: lint book-clean pytest

bench: setup bwrap postgres chromium book
	$(BIN)/python tests/bench/bench_book_pages.py
	$(BIN)/python tests/bench/bench_project.py
	$(BIN)/python tests/bench/bench_grade.py
	$(BIN)/python tests/bench/bench_learning_loop.py
	$(BIN)/python tests/bench/bench_cluster.py

clean:
	rm -rf _build exercises/release exercises/submitted exercises/autograded exercises/feedback exercises/gradebook.db
