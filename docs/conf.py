"""Sphinx configuration of the cgda-gym documentation (``make docs``).

The pages are MyST Markdown. Before reading them, Sphinx runs the generators in
``_scripts/`` (as Gymnasium's docs do): one page per environment and built-in
action from the docstring and the spec, the results pages from
``benchmarks/results/*.md``, and the bad-input table from the cases of
``tests/test_bad_inputs.py``; they write into ``generated/`` (not committed).
"""

import os
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_scripts"))
os.environ.setdefault("MUJOCO_GL", "egl")

import cgda_gym  # noqa: E402

project = "cgda-gym"
author = "cgda-gym developers"
copyright = "cgda-gym developers, MIT licence"
release = version = cgda_gym.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "sphinxarg.ext",
]
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "_scripts", "measurements"]
html_theme = "furo"
html_title = f"cgda-gym {release}"
html_static_path = ["_static"]
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "description"
autodoc_inherit_docstrings = False  # gymnasium's own step/reset texts are not ours
napoleon_google_docstring = True
napoleon_numpy_docstring = False
suppress_warnings = ["myst.header"]


def _generate(app):
    import gen_bad_inputs
    import gen_environments
    import gen_results

    out = DOCS / "generated"
    gen_environments.main(out)
    gen_results.main(out)
    gen_bad_inputs.main(out)


_LITERAL = re.compile(r"(``.*?``)")
_BORDER = re.compile(r"^=+( +=+)+ *$")  # a simple table's rule
_ITEM = re.compile(r"^(?:[*+-] |\d+\. |:|\.\. )")


def _plain(line: str) -> bool:
    """A paragraph's line at the margin: not a list item, field or directive,
    and not the ``::`` that already opens a literal block."""
    return bool(line.strip()) and not line.startswith(" ") and not line.endswith("::") \
        and not _ITEM.match(line)


def _docstring(app, what, name, obj, options, lines):
    """Docstrings are written to be read as text; three things in them are
    not reStructuredText, and are mended here rather than in the code:

    * CGDAEnv's docstring is Markdown (Gymnasium's layout): it has its own page;
    * ``|x - y|`` outside literals would be a substitution: escaped;
    * an indented block right after a module docstring's paragraph (a usage
      example, such as ``cgda bench``'s) is made a literal block.
    """
    if name == "cgda_gym.task.env.CGDAEnv":
        lines[:] = ["The ``CGDA-v0`` environment: its documentation is the "
                    ":doc:`CGDA-v0 page </generated/environments/cgda-v0>`."]
        return
    for i, line in enumerate(lines):
        lines[i] = "".join(part if part.startswith("``") else part.replace("|", "\\|")
                           for part in _LITERAL.split(line))
    if what == "module":  # an indented block after a paragraph is a usage example: literal
        i = 1
        while i < len(lines):
            borders = [k for k, line in enumerate(lines) if _BORDER.match(line)]
            before = lines[i - 1] if lines[i - 1].strip() else (lines[i - 2] if i >= 2 else "")
            in_table = borders and borders[0] < i < borders[-1]
            if lines[i].startswith(" ") and lines[i].strip() and _plain(before) and not in_table:
                lines[i:i] = ["", "::", ""]
                i += 3
            i += 1


def setup(app):
    app.connect("builder-inited", _generate)
    app.connect("autodoc-process-docstring", _docstring)
