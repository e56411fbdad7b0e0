"""Docstrings checked as reStructuredText (the Sphinx extension ``nh_docs_gen`` connects it).

A docstring that is not valid reStructuredText is shown verbatim (a literal block) and fails the
build with a warning, unless its object is listed in ``docs/docstring_debt.txt``, the docstrings
not fixed yet. ``NH_DOCS_DEBT=write make docs`` rewrites that list from a build (after a module
moves); a listed docstring that has become valid fails the build until it leaves the list.
"""

from __future__ import annotations

import io
import os
import re
from pathlib import Path
from typing import Any

#: one object name per line: docstrings shown verbatim (a literal block) because they are not
#: valid reStructuredText yet; any other invalid docstring fails the build
DEBT_FILE = Path(__file__).resolve().parents[1] / "docstring_debt.txt"
#: ``NH_DOCS_DEBT=write make docs`` rewrites DEBT_FILE from the build (after a module move)
DEBT_ENV = "NH_DOCS_DEBT"
_ROLE = re.compile(r":(?:\w+:)?\w+:`([^`]*)`")


def rst_problems(text: str, env: Any = None) -> list[str]:
    """The docutils warnings and errors of ``text`` parsed alone (Sphinx roles are replaced by
    literals first: they are checked by Sphinx itself; ``env``: the Sphinx build environment,
    which Sphinx's own directives need)."""
    import docutils.core

    text = _ROLE.sub(lambda m: "``" + m.group(1).replace("`", "") + "``", text)
    stream = io.StringIO()
    settings = {
        "report_level": 2,
        "halt_level": 5,
        "warning_stream": stream,
        "file_insertion_enabled": False,
        "raw_enabled": False,
    }
    if env is not None:
        settings["env"] = env
    try:
        doc = docutils.core.publish_doctree(text, settings_overrides=settings)
    except Exception as exc:  # a Sphinx directive that needs a real document: Sphinx checks it
        return [] if env is not None else [f"{type(exc).__name__}: {exc}"]
    del doc
    return re.findall(r"\((?:WARNING|ERROR|SEVERE)/\d\) (.*)", stream.getvalue())


class DocstringDebt:
    """``autodoc-process-docstring``: a docstring that is not valid reStructuredText is shown
    verbatim; it fails the build (a warning) unless its object is listed in :data:`DEBT_FILE`."""

    def __init__(self) -> None:
        self.listed = set()
        if DEBT_FILE.is_file():
            lines = DEBT_FILE.read_text(encoding="utf-8").splitlines()
            self.listed = {ln.strip() for ln in lines if ln.strip() and not ln.startswith("#")}
        self.invalid: set[str] = set()
        self.valid_listed: set[str] = set()
        self.write = os.environ.get(DEBT_ENV) == "write"

    def process(
        self, app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]
    ) -> None:
        from sphinx.util import logging

        owner = getattr(obj, "__module__", None)
        if what != "module" and isinstance(owner, str) and not name.startswith(owner + "."):
            return  # an imported member: autodoc skips it here, it is checked where it is defined
        problems = rst_problems("\n".join(lines), app.env) if lines else []
        if not problems:
            if name in self.listed:
                self.valid_listed.add(name)
            return
        self.invalid.add(name)
        if name not in self.listed and not self.write:
            logging.getLogger(__name__).warning(
                "docstring of %s is not valid reStructuredText (%s): fix it, or list it in "
                "docs/docstring_debt.txt",
                name,
                problems[0],
            )
        lines[:] = ["::", ""] + ["    " + ln for ln in lines] + [""]

    def finished(self, app: Any, exc: Exception | None) -> None:
        from sphinx.util import logging

        if exc is not None:
            return
        if self.write:
            DEBT_FILE.write_text(
                "# docstrings shown verbatim: not valid reStructuredText yet (docs/_ext/"
                "nh_docs_gen.py; NH_DOCS_DEBT=write make docs rewrites this list)\n"
                + "".join(f"{n}\n" for n in sorted(self.invalid)),
                encoding="utf-8",
            )
            return
        log = logging.getLogger(__name__)
        for name in sorted(self.valid_listed - self.invalid):
            log.warning(
                "docstring of %s is valid now: remove it from docs/docstring_debt.txt", name
            )
