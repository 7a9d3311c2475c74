"""``autograder mark``: a local page to grade written answers with their rubric, one at a time.

The page shows one student's answer to one written part (escaped: nothing the student wrote
becomes markup; math typeset by the local MathJax with its ``ui/safe`` filter), the part's
rubric items as checkboxes with their points, its comment bank as buttons that add a comment
to the comment box, an optional explicit score, and saves through
:func:`autograder.gradebook.rubric.mark` into nbgrader's gradebook.

The server is the standard library's, bound to 127.0.0.1 on a random port (or ``--port``).
Like Jupyter it prints a URL with a random token; the first visit trades the token for an
``HttpOnly``, ``SameSite=Strict`` cookie and drops it from the address bar. Every request
needs the token (query or cookie) and a ``Host`` of this server (no DNS rebinding); a POST
also needs the page's CSRF token, a form content type and, when the browser sends one, this
server's ``Origin``. Every page is sent with a Content-Security-Policy that allows only this
server's own scripts (no inline script), no frames, no form target elsewhere.
"""

from __future__ import annotations

import hashlib
import html
import mimetypes
import secrets
import sys
import threading
import urllib.parse
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from autograder.course.directory import Course, CourseError
from autograder.gradebook.rubric import (
    answer_state,
    answer_text,
    mark,
    written_parts,
)
from autograder.grading.notebooks import clean_markdown
from autograder.reports.feedback import mathjax_source

__all__ = ["MarkingServer", "serve", "CSP", "MAX_BODY"]

#: Largest POST body taken (a comment is at most 20,000 characters).
MAX_BODY = 256 * 1024

CSP = ("default-src 'none'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
       "font-src 'self'; img-src 'self' data:; connect-src 'self'; form-action 'self'; "
       "frame-ancestors 'none'; base-uri 'none'")
# MathJax's CHTML output sets style attributes and a <style> element: 'unsafe-inline' for
# styles only; scripts come from this server's files alone.

_COOKIE = "autograder_mark"

_MATHJAX_CONFIG = """window.MathJax = {
  loader: {load: ["ui/safe"]},
  tex: {inlineMath: [["$", "$"], ["\\\\(", "\\\\)"]],
        displayMath: [["$$", "$$"], ["\\\\[", "\\\\]"]],
        processEscapes: true, processEnvironments: true, tags: "ams"},
  options: {enableMenu: false}
};
"""

_SCRIPT = """(function () {
  "use strict";
  var form = document.getElementById("marking");
  if (!form) { return; }
  var total = document.getElementById("items-total");
  var comment = document.getElementById("comment");
  function update() {
    var sum = 0;
    form.querySelectorAll("input[name=item]").forEach(function (box) {
      if (box.checked) { sum += parseFloat(box.dataset.points); }
    });
    total.textContent = String(Math.round(sum * 1000) / 1000);
  }
  form.addEventListener("change", update);
  form.querySelectorAll("button.bank").forEach(function (button) {
    button.addEventListener("click", function () {
      var text = button.dataset.comment;
      comment.value = comment.value.replace(/\\s+$/, "");
      comment.value += (comment.value ? "\\n\\n" : "") + text;
      button.setAttribute("aria-pressed", "true");
    });
  });
  update();
})();
"""

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5rem auto; max-width: 60rem;
       line-height: 1.45; padding: 0 1rem; }
.answer { border: 1px solid #888; border-radius: 4px; padding: .75rem 1rem;
          white-space: pre-wrap; overflow-wrap: anywhere; background: #fafafa; }
fieldset { margin: 1rem 0; } .item { margin: .3rem 0; }
.bank { display: block; margin: .3rem 0; text-align: left; }
button:focus, input:focus, textarea:focus, a:focus { outline: 3px solid #1a5fb4; }
textarea { width: 100%; min-height: 8rem; }
table { border-collapse: collapse; } td, th { padding: .2rem .6rem; text-align: left; }
.saved { background: #e8f5e9; padding: .5rem; } .error { background: #fdecea; padding: .5rem; }
"""


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _fmt(value) -> str:
    return "-" if value is None else f"{value:g}"


class MarkingServer:
    """The marking page of one assignment (optionally one part), on 127.0.0.1.

    Parameters
    ----------
    course : Course
    assignment : str
    part : str, optional
        Only this written part's answers.
    port : int
        0 for a free port.

    """

    def __init__(self, course: Course, assignment: str, part: str | None = None,
                 port: int = 0, host: str = "127.0.0.1"):
        self.course, self.assignment = course, assignment
        parts = written_parts(course, assignment)
        if part is not None:
            parts = [p for p in parts if p.cell == part]
            if not parts:
                known = ", ".join(p.cell for p in written_parts(course, assignment))
                raise CourseError(f"no written part {part!r} in {assignment} (written "
                                  f"parts: {known or 'none'})")
        if not parts:
            raise CourseError(f"{assignment} has no written (manually graded) parts")
        self.parts = parts
        self.token = secrets.token_urlsafe(32)
        self.csrf = secrets.token_urlsafe(32)
        self.mathjax = mathjax_source()
        try:
            self.httpd = ThreadingHTTPServer((host, port), _handler(self))
        except OSError as exc:
            raise CourseError(f"cannot serve the marking page on {host}:{port}: "
                              f"{exc.strerror or exc} (choose another --port)") from None
        self.httpd.daemon_threads = True
        self.port = self.httpd.server_address[1]
        self.hosts = {f"127.0.0.1:{self.port}", f"localhost:{self.port}"}
        self.lock = threading.Lock()  # one save at a time

    @property
    def url(self) -> str:
        """The URL to open (with the token)."""
        return f"http://127.0.0.1:{self.port}/?token={self.token}"

    def rows(self) -> list:
        """Return every answer of the parts served, with its state (``answer_state``)."""
        return answer_state(self.course, self.assignment, self.parts)

    def serve_forever(self):
        """Serve until :meth:`shutdown`."""
        self.httpd.serve_forever(poll_interval=0.2)

    def shutdown(self):
        """Stop serving and close the socket."""
        self.httpd.shutdown()
        self.httpd.server_close()

    # -- pages ----------------------------------------------------------------------------

    def _page(self, title: str, body: str) -> str:
        return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                f"<title>{_e(title)}</title>"
                "<link rel=\"icon\" href=\"data:,\">"
                "<link rel=\"stylesheet\" href=\"/static/mark.css\">"
                "<script src=\"/static/mathjax-config.js\"></script>"
                "<script src=\"/static/mathjax/tex-chtml.js\" id=\"MathJax-script\" defer>"
                "</script></head><body><main>" + body +
                "</main><script src=\"/static/mark.js\"></script></body></html>")

    def index(self, message: str = "") -> str:
        """Return the list of answers: student, part, state, score; each a link."""
        lines = [f"<h1>Written answers of {_e(self.assignment)}</h1>", message,
                 "<table><thead><tr><th scope=\"col\">student</th><th scope=\"col\">part"
                 "</th><th scope=\"col\">state</th><th scope=\"col\">score</th></tr>"
                 "</thead><tbody>"]
        for row in self.rows():
            state = ("waiting" if row["waiting"] else
                     "graded" if row["score"] is not None else "unanswered (0)")
            query = urllib.parse.urlencode({"student": row["student"],
                                            "part": row["part"].cell})
            lines.append(f"<tr><td><a href=\"/answer?{_e(query)}\">{_e(row['student'])}</a>"
                         f"</td><td>{_e(row['part'].cell)}</td><td>{state}</td>"
                         f"<td>{_fmt(row['score'])} / {_fmt(row['part'].points)}</td></tr>")
        lines.append("</tbody></table>")
        return self._page(f"Marking {self.assignment}", "\n".join(lines))

    def answer(self, student: str, cell: str, message: str = "") -> str | None:
        """Return one answer with its rubric form (None if no such answer)."""
        rows = self.rows()
        keys = [(r["student"], r["part"].cell) for r in rows]
        if (student, cell) not in keys:
            return None
        at = keys.index((student, cell))
        row = rows[at]
        part = row["part"]
        raw = answer_text(self.course, self.assignment, student, part)
        text = clean_markdown(raw)
        nav = []
        for label, other in (("previous", at - 1), ("next", at + 1)):
            if 0 <= other < len(rows):
                query = urllib.parse.urlencode({"student": rows[other]["student"],
                                                "part": rows[other]["part"].cell})
                nav.append(f"<a href=\"/answer?{_e(query)}\" rel=\"{label[:4]}\">{label}</a>")
        nav.append("<a href=\"/\">all answers</a>")
        applied = set(row["applied"] or [])
        state = ("waiting for a person" if row["waiting"] else
                 f"graded: {_fmt(row['score'])} of {_fmt(part.points)}"
                 if row["score"] is not None else "not answered (0)")
        body = [f"<h1>{_e(self.assignment)}: {_e(part.cell)} ({_fmt(part.points)} points)"
                f"</h1>", f"<nav aria-label=\"answers\">{' | '.join(nav)}</nav>", message,
                f"<h2>Answer of {_e(student)} <small>({_e(state)}; answer {at + 1} of "
                f"{len(rows)})</small></h2>",
                f"<div class=\"answer\" id=\"answer\">{_e(text) or '<em>(empty)</em>'}</div>",
                "<form id=\"marking\" method=\"post\" action=\"/save\">",
                f"<input type=\"hidden\" name=\"csrf\" value=\"{_e(self.csrf)}\">",
                f"<input type=\"hidden\" name=\"student\" value=\"{_e(student)}\">",
                f"<input type=\"hidden\" name=\"part\" value=\"{_e(part.cell)}\">",
                f"<input type=\"hidden\" name=\"answer\" value=\"{_digest(raw)}\">"]
        if part.rubric is not None:
            body.append("<fieldset><legend>Rubric items (check what the answer earns)"
                        "</legend>")
            for number, item in enumerate(part.rubric.items):
                checked = " checked" if item.id in applied else ""
                body.append(
                    f"<div class=\"item\"><input type=\"checkbox\" name=\"item\" "
                    f"id=\"item-{number}\" value=\"{_e(item.id)}\" "
                    f"data-points=\"{item.points:g}\"{checked}> <label for=\"item-{number}\">"
                    f"<strong>{item.points:g}</strong> [{_e(item.id)}] {_e(item.text)}"
                    "</label></div>")
            body.append(f"<p>Items checked: <output id=\"items-total\" for=\"marking\">"
                        f"{sum(i.points for i in part.rubric.items if i.id in applied):g}"
                        f"</output> of {part.points:g} points</p></fieldset>")
        override = "" if row["score"] is None or (
            part.rubric is not None and row["applied"] is not None and abs(
                row["score"] - sum(i.points for i in part.rubric.items
                                   if i.id in applied)) < 1e-9) else f"{row['score']:g}"
        hint = ("empty: the sum of the items checked" if part.rubric is not None
                else "required: this part has no rubric")
        body.append(f"<p><label for=\"score\">Score ({hint})</label> <input id=\"score\" "
                    f"name=\"score\" type=\"number\" min=\"0\" max=\"{part.points:g}\" "
                    f"step=\"any\" value=\"{_e(override)}\"></p>")
        if part.rubric is not None and part.rubric.comments:
            body.append("<fieldset><legend>Comment bank (adds the comment to the box)"
                        "</legend>")
            for comment in part.rubric.comments:
                body.append(f"<button type=\"button\" class=\"bank\" aria-pressed=\"false\" "
                            f"data-comment=\"{_e(comment)}\">{_e(comment)}</button>")
            body.append("</fieldset>")
        body.append(f"<p><label for=\"comment\">Comment to the student</label><br>"
                    f"<textarea id=\"comment\" name=\"comment\">{_e(row['comment'])}"
                    "</textarea></p>")
        body.append("<p><button type=\"submit\" name=\"then\" value=\"next\">Save and next"
                    "</button> <button type=\"submit\" name=\"then\" value=\"stay\">Save"
                    "</button></p></form>")
        return self._page(f"{self.assignment} {part.cell} {student}", "\n".join(body))

    def save(self, form: dict) -> tuple:
        """Save a POSTed form; return ``(student, part, next (student, part) or None)``."""
        def one(name):
            values = form.get(name, [])
            if len(values) != 1:
                raise CourseError(f"the form needs one {name!r}, got {len(values)}")
            return values[0]

        student, cell = one("student"), one("part")
        if cell not in {p.cell for p in self.parts}:
            raise CourseError(f"no written part {cell!r} here")
        raw = form.get("score", [""])[0].strip()
        try:
            score = float(raw) if raw else None
        except ValueError:
            raise CourseError(f"the score must be a number, got {raw[:40]!r}") from None
        part = next(p for p in self.parts if p.cell == cell)
        # A regrade between showing the answer and saving may have brought another text:
        # a person's marks are for the text they read.
        shown = answer_text(self.course, self.assignment, student, part)
        if one("answer") != _digest(shown):
            raise CourseError(f"{student}'s answer to {cell} changed since the page was "
                              "loaded (a regrade): reload it and mark what it says now")
        with self.lock:
            mark(self.course, self.assignment, student, cell, form.get("item", []),
                 form.get("comment", [""])[0], score)
        rows = self.rows()
        keys = [(r["student"], r["part"].cell) for r in rows]
        at = keys.index((student, cell)) if (student, cell) in keys else -1
        later = [k for r, k in zip(rows[at + 1:], keys[at + 1:], strict=True) if r["waiting"]]
        return student, cell, (later[0] if later else
                               keys[at + 1] if 0 <= at < len(keys) - 1 else None)

    def static(self, path: str) -> tuple | None:
        """``(bytes, content type)`` of a static file, or None."""
        own = {"mark.js": (_SCRIPT, "text/javascript"), "mark.css": (_STYLE, "text/css"),
               "mathjax-config.js": (_MATHJAX_CONFIG, "text/javascript")}
        if path in own:
            text, kind = own[path]
            return text.encode("utf-8"), kind + "; charset=utf-8"
        if not path.startswith("mathjax/"):
            return None
        root = self.mathjax.resolve()
        target = (root / path[len("mathjax/"):]).resolve()
        if not target.is_relative_to(root) or not target.is_file():
            return None
        kind = mimetypes.guess_type(target.name)[0] or "application/octet-stream"
        if target.suffix == ".js":
            kind = "text/javascript; charset=utf-8"
        return target.read_bytes(), kind


class _Refused(Exception):
    """A request the marking page answers with an error status and a one-line reason."""

    def __init__(self, status: HTTPStatus, why: str):
        super().__init__(why)
        self.status = status


class _MarkingHandler(BaseHTTPRequestHandler):
    """The marking page's requests; :func:`_handler` binds it to one :class:`MarkingServer`."""

    server_version = "autograder-mark"
    sys_version = ""
    marking: MarkingServer  # set by _handler

    def log_message(self, format, *args):  # noqa: A002 - the base class's name
        pass  # the grader's terminal shows only what this command prints

    def _send(self, status, body: bytes = b"", kind="text/html; charset=utf-8", headers=()):
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Content-Security-Policy", CSP)
        self.send_header("X-Content-Type-Options", "nosniff")
        # "same-origin", not "no-referrer": with no referrer a browser sends the form's
        # Origin as "null", which the POST check refuses.
        self.send_header("Referrer-Policy", "same-origin")
        self.send_header("Cache-Control", "no-store")
        for name, value in headers:
            self.send_header(name, value)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _refuse(self, status, why):
        self._send(status, f"{status.value} {status.phrase}: {why}\n".encode(),
                   "text/plain; charset=utf-8")

    def _cookie_token(self):
        for part in self.headers.get("Cookie", "").split(";"):
            name, _, value = part.strip().partition("=")
            if name == _COOKIE:
                return value
        return None

    def _check_allowed(self, query) -> None:
        """Refuse a request to an unknown Host or without the server's token."""
        if self.headers.get("Host") not in self.marking.hosts:
            raise _Refused(HTTPStatus.FORBIDDEN, "unknown Host")
        given = query.get("token", [None])[0] or self._cookie_token() or ""
        if not secrets.compare_digest(given.encode(), self.marking.token.encode()):
            raise _Refused(HTTPStatus.FORBIDDEN,
                           "open the URL with the token that `autograder mark` printed")

    def do_GET(self):  # noqa: N802 - http.server's name
        try:
            self._get()
        except _Refused as refused:
            self._refuse(refused.status, str(refused))
        except CourseError as exc:
            self._refuse(HTTPStatus.INTERNAL_SERVER_ERROR, str(exc))

    do_HEAD = do_GET  # noqa: N815

    def _get(self):
        url = urllib.parse.urlsplit(self.path)
        query = urllib.parse.parse_qs(url.query)
        self._check_allowed(query)
        if "token" in query:  # the token goes into a cookie and out of the address bar
            rest = urllib.parse.urlencode([(k, v) for k, vs in query.items()
                                           for v in vs if k != "token"])
            cookie = f"{_COOKIE}={self.marking.token}; HttpOnly; SameSite=Strict; Path=/"
            self._send(HTTPStatus.SEE_OTHER, headers=(
                ("Location", url.path + (f"?{rest}" if rest else "")),
                ("Set-Cookie", cookie)))
            return
        if url.path.startswith("/static/"):
            found = self.marking.static(url.path[len("/static/"):])
            if found is None:
                raise _Refused(HTTPStatus.NOT_FOUND, "no such file")
            self._send(HTTPStatus.OK, found[0], found[1])
            return
        message = ""
        if query.get("saved"):
            message = f"<p class=\"saved\" role=\"status\">Saved: {_e(query['saved'][0])}</p>"
        if url.path == "/":
            page = self.marking.index(message)
        elif url.path == "/answer":
            page = self.marking.answer(query.get("student", [""])[0],
                                       query.get("part", [""])[0], message)
            if page is None:
                raise _Refused(HTTPStatus.NOT_FOUND, "no such answer")
        else:
            raise _Refused(HTTPStatus.NOT_FOUND, "no such page")
        self._send(HTTPStatus.OK, page.encode("utf-8"))

    def do_POST(self):  # noqa: N802 - http.server's name
        try:
            self._post()
        except _Refused as refused:
            self._refuse(refused.status, str(refused))

    def _read_form(self) -> dict:
        """Read the POSTed form of a request from this site, within :data:`MAX_BODY` bytes."""
        origin = self.headers.get("Origin")
        if origin is not None and urllib.parse.urlsplit(origin).netloc not in self.marking.hosts:
            raise _Refused(HTTPStatus.FORBIDDEN, "a form from another site")
        kind = self.headers.get("Content-Type", "").split(";")[0].strip()
        if urllib.parse.urlsplit(self.path).path != "/save" \
                or kind != "application/x-www-form-urlencoded":
            raise _Refused(HTTPStatus.BAD_REQUEST, "POST /save takes a form")
        try:
            length = int(self.headers.get("Content-Length", ""))
        except ValueError:
            raise _Refused(HTTPStatus.LENGTH_REQUIRED, "no Content-Length") from None
        if not 0 <= length <= MAX_BODY:
            raise _Refused(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, f"at most {MAX_BODY} bytes")
        try:
            return urllib.parse.parse_qs(self.rfile.read(length).decode("utf-8"),
                                         keep_blank_values=True, max_num_fields=200,
                                         strict_parsing=False)
        except (UnicodeDecodeError, ValueError):
            raise _Refused(HTTPStatus.BAD_REQUEST, "the form is not UTF-8 form data") from None

    def _post(self):
        self._check_allowed({})
        form = self._read_form()
        given = form.get("csrf", [""])[0]
        if not secrets.compare_digest(given.encode(), self.marking.csrf.encode()):
            raise _Refused(HTTPStatus.FORBIDDEN,
                           "the form's CSRF token is missing or wrong: reload the page")
        try:
            student, cell, following = self.marking.save(form)
        except CourseError as exc:
            raise _Refused(HTTPStatus.BAD_REQUEST, str(exc)) from None
        stay = form.get("then", ["next"])[0] == "stay" or following is None
        student_, cell_ = (student, cell) if stay else following
        query = urllib.parse.urlencode({"student": student_, "part": cell_,
                                        "saved": f"{student} {cell}"})
        self._send(HTTPStatus.SEE_OTHER, headers=(("Location", f"/answer?{query}"),))


def _handler(server: MarkingServer) -> type:
    """Return a request handler class bound to ``server`` (http.server makes one per request)."""
    return type("Handler", (_MarkingHandler,), {"marking": server})


def serve(course: Course, assignment: str, part: str | None = None, port: int = 0) -> int:
    """Run the marking page until Ctrl-C; print its URL first. Returns 0."""
    server = MarkingServer(course, assignment, part, port)
    print(f"marking {assignment}: open {server.url}  (Ctrl-C to stop)", file=sys.stderr,
          flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.httpd.server_close()
    return 0
