"""Let Sphinx read and write the book in parallel (``python book/build.py --jobs N``).

Two extensions the book uses return no metadata from ``setup()``, so Sphinx assumes each is
unsafe for parallel processing, warns (an error under ``-W``) and builds serially:

* ``sphinx-mathjax-offline`` (0.0.2) only copies MathJax into ``_static`` at
  ``build-finished``, which runs once, in the main process;
* ``sphinx_multitoc_numbering`` (set up by Jupyter Book after the other extensions) replaces
  ``TocTreeCollector.assign_section_numbers``, which Sphinx calls in the main process on the
  merged environment, after the parallel reading; the numbers reach the writers with it.

Neither keeps state of its own in a process, so both are declared safe here, just before
Sphinx asks (``env-before-read-docs``; writing is asked after reading).

And ``sphinx_proof`` (0.2) declares itself safe, but its ``prf`` domain lacks the
``merge_domaindata`` a parallel read calls. The domain keeps nothing in its data (its proofs
live in ``env.proof_list``, which the extension merges itself at ``env-merge-info``), so
:class:`ProofDomain` merges nothing, and refuses if a later sphinx_proof keeps something there.
"""

from __future__ import annotations

from sphinx_proof.domain import ProofDomain as _SphinxProofDomain

#: Extensions declared safe for parallel reading and writing, and why (module docstring).
DECLARED_SAFE = ("sphinx-mathjax-offline", "sphinx_multitoc_numbering")


def declare_parallel_safe(app, env, docnames):
    """Mark the extensions of :data:`DECLARED_SAFE` that are loaded as parallel-safe."""
    for name in DECLARED_SAFE:
        extension = app.extensions.get(name)
        if extension is not None:
            extension.parallel_read_safe = extension.parallel_write_safe = True


class ProofDomain(_SphinxProofDomain):
    """sphinx_proof's ``prf`` domain with the (empty) merge of a parallel read."""

    def merge_domaindata(self, docnames, otherdata):
        """Merge nothing: the domain's data holds only its version (module docstring)."""
        kept = set(otherdata) - {"version"}
        if kept:
            raise NotImplementedError(
                f"sphinx_proof's domain now keeps {sorted(kept)} in its data, which "
                "book/_ext/parallel_build.py does not merge: build with --jobs 1")


def setup(app):
    """Connect :func:`declare_parallel_safe` ahead of other handlers of the event and put
    :class:`ProofDomain` in place of sphinx_proof's (loaded before this extension)."""
    app.connect("env-before-read-docs", declare_parallel_safe, priority=100)
    app.add_domain(ProofDomain, override=True)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
