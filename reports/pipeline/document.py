"""The report as one list of Markdown blocks, written as report.md and, through Python-Markdown (Debian's
python3-markdown, with its tables extension), as a self-contained index.html beside the figures."""
import html

import markdown

STYLE = ("body{font-family:sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}"
         "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}"
         "td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}"
         "td:first-child,th:first-child{text-align:left}img{max-width:100%}code{background:#f3f3f3}")


def cell(value):
    return str(value).replace("|", "\\|").replace("\n", " ")


class Document:
    def __init__(self, title):
        self.title, self.blocks = title, [f"# {title}"]

    def section(self, text, anchor):
        self.blocks.append((f"## {text}", f" {{#{anchor}}}"))  # the anchor for the HTML only

    def para(self, text):
        if text:
            self.blocks.append(text)

    def table(self, header, rows):
        if rows:
            self.blocks.append("\n".join(["| " + " | ".join(cell(h) for h in header) + " |",
                                          "|" + "---|" * len(header)]
                                         + ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]))

    def figure(self, name, caption):
        self.blocks.append(f"![{cell(caption)}]({name})\n\n*{caption}*")

    def markdown(self, anchors=False):
        return "\n\n".join(b if isinstance(b, str) else b[0] + (b[1] if anchors else "") for b in self.blocks) + "\n"

    def html(self):
        body = markdown.markdown(self.markdown(anchors=True), extensions=["tables", "attr_list"])
        return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                f"<title>{html.escape(self.title)}</title><style>{STYLE}</style></head><body>\n{body}\n"
                "</body></html>\n")
