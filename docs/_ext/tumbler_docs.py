"""Local Sphinx extension: ``.. package-notes:: FILE.md``.

Includes a Markdown page written by a package's authors (``docs/FILE.md``):
parsed with MyST when ``myst_parser`` is installed, otherwise shown verbatim
in a literal block.  A page that does not exist yet gives a short note
instead (no warning), so the site builds while the packages are written.
"""

import os

from docutils import nodes
from docutils.parsers.rst import Directive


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


def setup(app):
    app.add_directive("package-notes", PackageNotes)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
