"""Generated tables in the documentation: a table lives in a Markdown file between the lines
`<!-- NAME:begin -->` and `<!-- NAME:end -->`, and the script that measures it splices it in,
so that no figure in docs/ is copied by hand.
"""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def block(text, name):
    """The content between the markers of `name` in `text`."""
    m = re.search(rf"<!-- {re.escape(name)}:begin -->\n(.*?)<!-- {re.escape(name)}:end -->", text, re.S)
    if m is None:
        raise ValueError(f"no <!-- {name}:begin/end --> markers")
    return m.group(1)


def splice(path, name, content):
    """Replace the content between the markers of `name` in the file `path` by `content`."""
    path = Path(path)
    text = path.read_text()
    old = block(text, name)
    begin = text.index(f"<!-- {name}:begin -->\n") + len(f"<!-- {name}:begin -->\n")
    path.write_text(text[:begin] + content.rstrip("\n") + "\n" + text[begin + len(old):])
