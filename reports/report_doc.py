"""A tiny document model written twice: as Markdown (report.md) and as static HTML
(index.html, no scripts, no external resources). Both come from the same blocks, so the
numbers in the two files are the same strings.
"""

import html
import re


class Document:
    def __init__(self, title):
        self.title = title
        self.blocks = []

    def heading(self, level, text):
        self.blocks.append(("h", level, text))

    def para(self, text):
        self.blocks.append(("p", text))

    def items(self, lines):
        if lines:
            self.blocks.append(("list", list(lines)))

    def table(self, key, columns, rows, colours=None):
        """`key` names the table in a Markdown comment, so tests and scripts can find it;
        `colours[i][j]`, a CSS colour or "", is cell (i, j)'s background in HTML."""
        self.blocks.append(("table", key, [str(c) for c in columns],
                            [[str(c) for c in r] for r in rows], colours))

    def collapsed_table(self, key, columns, rows, what):
        """A table collapsed in HTML behind "Show the table: `what` (N rows)"; Markdown keeps
        it in full."""
        self.details("Show the table: %s (%d rows)" % (what, len(rows)))
        self.table(key, columns, rows)
        self.end_details()

    def details(self, summary):
        """Start a block collapsed in HTML (<details>, `summary` its visible line) up to the
        matching end_details(); Markdown shows the content as is (for diffs)."""
        self.blocks.append(("details", summary))

    def end_details(self):
        self.blocks.append(("/details",))

    def image(self, path, caption):
        """`path` is relative to the output directory."""
        self.blocks.append(("img", path, caption))

    # Markdown ------------------------------------------------------------------------------

    def markdown(self):
        out = ["# " + self.title, ""]
        for b in self.blocks:
            if b[0] == "h":
                out += ["#" * (b[1] + 1) + " " + b[2], ""]
            elif b[0] == "p":
                out += [b[1], ""]
            elif b[0] == "list":
                out += ["- " + _md_inline(x) for x in b[1]] + [""]
            elif b[0] == "table":
                _, key, cols, rows, _ = b
                out.append("<!-- table: %s -->" % key)
                out.append("| " + " | ".join(_md_cell(c) for c in cols) + " |")
                out.append("|" + "|".join("---" for _ in cols) + "|")
                for r in rows:
                    out.append("| " + " | ".join(_md_cell(c) for c in r) + " |")
                out.append("")
            elif b[0] == "img":
                out += ["![%s](%s)" % (_md_inline(b[2]).replace("]", ")"), b[1]), ""]
            elif b[0] == "details":
                out += ["_%s:_" % _md_inline(b[1]), ""]
        return "\n".join(out) + "\n"

    # HTML ----------------------------------------------------------------------------------

    def html(self):
        e = html.escape
        out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
               "<title>%s</title>" % e(self.title), "<style>", _CSS, "</style></head><body>",
               "<h1>%s</h1>" % e(self.title)]
        toc = [(i, b[2]) for i, b in enumerate(self.blocks) if b[0] == "h" and b[1] == 1]
        if toc:
            out.append('<nav><ul>' + "".join('<li><a href="#s%d">%s</a></li>' % (i, e(t))
                                             for i, t in toc) + "</ul></nav>")
        out.append("<main>")
        for i, b in enumerate(self.blocks):
            if b[0] == "h":
                out.append('<h%d id="s%d">%s</h%d>' % (b[1] + 1, i, e(b[2]), b[1] + 1))
            elif b[0] == "p":
                out.append("<p>%s</p>" % e(b[1]))
            elif b[0] == "list":
                out.append("<ul>" + "".join("<li>%s</li>" % e(x) for x in b[1]) + "</ul>")
            elif b[0] == "table":
                _, key, cols, rows, colours = b
                out.append('<div class="scroll"><table data-key="%s">' % e(key))
                out.append("<tr>" + "".join("<th>%s</th>" % e(c) for c in cols) + "</tr>")
                for i, r in enumerate(rows):
                    bg = colours[i] if colours and i < len(colours) else []
                    out.append("<tr>" + "".join(
                        _html_cell(c, bg[j] if j < len(bg) else "") for j, c in enumerate(r))
                        + "</tr>")
                out.append("</table></div>")
            elif b[0] == "details":
                out.append("<details><summary>%s</summary>" % e(b[1]))
            elif b[0] == "/details":
                out.append("</details>")
            elif b[0] == "img":
                out.append('<figure><a href="%s"><img src="%s" alt="%s"></a>'
                           "<figcaption>%s</figcaption></figure>"
                           % (e(b[1]), e(b[1]), e(b[2]), e(b[2])))
        out.append("</main></body></html>")
        return "\n".join(out) + "\n"


_CSS = """
body { font-family: sans-serif; margin: 0; }
nav { position: fixed; top: 0; left: 0; bottom: 0; width: 15em; overflow-y: auto;
      background: #f4f4f8; border-right: 1px solid #ccc; font-size: 0.85em; }
nav ul { list-style: none; padding: 0.5em 0.8em; margin: 0; }
nav li { margin: 0.25em 0; }
nav a { color: #225; text-decoration: none; }
main, body > h1 { margin-left: 17em; margin-right: 1.5em; max-width: 90em; }
h2 { border-top: 1px solid #ccc; padding-top: 0.6em; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: right; }
th { background: #eee; }
td.text { text-align: left; }
td.failed { background: #fdd; color: #900; font-weight: bold; text-align: left; }
td.skipped { background: #eee; color: #666; text-align: left; }
div.scroll { overflow-x: auto; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; }
img { max-width: 100%; border: 1px solid #ccc; }
figcaption { font-size: 0.85em; color: #444; }
details { margin: 0.5em 0 1em 0; }
table[data-key="summary"] td, table[data-key="fastest"] td { white-space: nowrap; }
table[data-key="summary"] { font-size: 0.82em; }
summary { cursor: pointer; color: #225; }
"""

_NUMBER = re.compile(r"^-?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?$|^-?inf$|^nan$")


def _html_cell(text, background=""):
    if text.startswith("FAILED"):
        cls = "failed"
    elif text.startswith("skipped"):
        cls = "skipped"
    elif _NUMBER.match(text):
        cls = ""
    else:
        cls = "text"
    attr = ' class="%s"' % cls if cls else ""
    if background:
        attr += ' style="background: %s"' % html.escape(background)
    return "<td%s>%s</td>" % (attr, html.escape(text))


def _md_inline(text):
    return str(text).replace("\n", " ")


def _md_cell(text):
    return _md_inline(text).replace("|", "\\|")
