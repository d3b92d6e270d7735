"""Local Sphinx extension of the tumbler documentation.

``.. package-notes:: FILE.md``
   Includes a Markdown page written by a package's authors (``docs/FILE.md``):
   parsed with MyST when ``myst_parser`` is installed, otherwise shown
   verbatim in a literal block.  A page that does not exist yet gives a short
   note instead (no warning), so the site builds while the packages are
   written.

``.. optional-automodule:: MODULE``
   With the option ``:title:`` (a section title, underlined with ``~``): the
   section and ``automodule:: MODULE`` with its ``__all__`` members when
   ``MODULE`` can be imported; nothing, and no warning, otherwise.  The API
   page thus lists a module of the application as soon as it is merged, with
   no edit of the page.  A module that is found but fails to import still
   fails the build (through ``automodule``).  (The ``automodule`` text is made
   here, not written in the page, so that autosummary's scan of the sources
   does not try to import a missing module.)
"""

import importlib.util
import os

from docutils import nodes
from docutils.parsers.rst import Directive, directives


class PackageNotes(Directive):
    required_arguments = 1
    has_content = False

    def run(self):
        env = self.state.document.settings.env
        rel = self.arguments[0]
        path = os.path.join(env.srcdir, rel)
        if not os.path.exists(path):
            para = nodes.paragraph(text=f"(The package authors' notes, {rel}, are not written yet.)")
            return [para]
        env.note_dependency(path)
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        try:
            from myst_parser.parsers.docutils_ import Parser  # noqa: F401
            from myst_parser.mdit_to_docutils.base import make_document  # noqa: F401
            have_myst = "myst_parser" in env.app.extensions
        except ImportError:
            have_myst = False
        if have_myst:
            from docutils.statemachine import StringList

            self.state_machine.insert_input(
                StringList([f".. include:: /{rel}", "   :parser: myst_parser.sphinx_"], source=path),
                path)
            return []
        block = nodes.literal_block(text, text)
        block["language"] = "markdown"
        return [nodes.paragraph(text=f"From {rel} (shown as Markdown source; install "
                                     "myst-parser to render it):"), block]


def _importable(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):  # a missing parent package
        return False


class OptionalAutomodule(Directive):
    required_arguments = 1
    has_content = False
    option_spec = {"title": directives.unchanged_required}

    def run(self):
        name = self.arguments[0]
        if not _importable(name):
            return []
        title = self.options.get("title", f"``{name}``")
        lines = [title, "~" * len(title), "", f".. automodule:: {name}", "   :members:",
                 "   :imported-members:", ""]
        source = self.state_machine.get_source(self.lineno)
        self.state_machine.insert_input(lines, source)
        return []


def setup(app):
    app.add_directive("package-notes", PackageNotes)
    app.add_directive("optional-automodule", OptionalAutomodule)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
