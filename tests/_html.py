"""Reading an HTML page in tests as a reader sees it: its text, its tables, its tags (stdlib html.parser)."""

from __future__ import annotations

from html.parser import HTMLParser


class Page(HTMLParser):
    """A parsed page.

    Attributes:
      text: the text a reader sees (scripts and styles left out), whitespace collapsed.
      tables: table id -> {"head": [header texts], "rows": [[cell texts]], "sort": [[data-sort values]],
        "links": [[href or None]]}.
      tags: every start tag as (name, attributes dict), in document order.
    """

    def __init__(self, html: str):
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.tables: dict[str, dict[str, list]] = {}
        self._text: list[str] = []
        self._skip = 0
        self._table: dict[str, list] | None = None
        self._cell: list[str] | None = None
        self._in_head = False
        self.feed(html)
        self.close()
        self.text = " ".join(" ".join(self._text).split())

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append((tag, attrs))
        if tag in ("script", "style"):
            self._skip += 1
        elif tag == "table":
            self._table = {"head": [], "rows": [], "sort": [], "links": []}
            self.tables[attrs.get("id") or f"table{len(self.tables)}"] = self._table
        elif tag == "thead":
            self._in_head = True
        elif tag == "tr" and self._table is not None and not self._in_head:
            for key in ("rows", "sort", "links"):
                self._table[key].append([])
        elif tag in ("td", "th") and self._table is not None:
            self._cell = []
            if tag == "td":
                self._table["sort"][-1].append(attrs.get("data-sort"))
                self._table["links"][-1].append(None)
        elif tag == "a" and self._cell is not None and self._table is not None and not self._in_head:
            self._table["links"][-1][-1] = attrs.get("href")

    def handle_endtag(self, tag):
        if tag in ("script", "style"):
            self._skip -= 1
        elif tag == "thead":
            self._in_head = False
        elif tag in ("td", "th") and self._cell is not None and self._table is not None:
            text = " ".join("".join(self._cell).split())
            (self._table["head"] if self._in_head else self._table["rows"][-1]).append(text)
            self._cell = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._skip:
            return
        self._text.append(data)
        if self._cell is not None:
            self._cell.append(data)

    def column(self, table: str, header: str) -> list[str]:
        """The texts of one column of a table, by its header text."""
        t = self.tables[table]
        k = t["head"].index(header)
        return [row[k] for row in t["rows"]]
