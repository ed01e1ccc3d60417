"""The bench report as one HTML page (``report.html``), from the same lines as ``report.md``.

One self-contained file: styles and a few lines of script inline, the figures beside it by
relative links, nothing fetched. At the top the verdict table (a row per promise, a column per
plant: the verdict, its margin and its robustness mark, a link to the scenario's section), then
the findings (a line each, linking to its section), then every section collapsed
(``<details>``), its tables sortable by a click on a column's header. The verdicts keep their
meaning in grey scale: each cell says PASS, FAIL or n/a in words, a failure in bold within a
heavy border.

The sections are the markdown report's own lines, rendered by :func:`markdown` (the subset the
report writes: headings, paragraphs, lists, tables, fenced code, figures, emphasis, code and
links).
"""

import html
import re
from dataclasses import dataclass
from pathlib import Path

STYLE = """
:root { color-scheme: light; --pass: #d8f0d8; --fail: #f6d0d0; --na: #eeeeee; }
* { box-sizing: border-box; }
body { font: 15px/1.45 system-ui, sans-serif; margin: 0 auto; padding: 1rem; max-width: 78rem;
       color: #1a1a1a; overflow-wrap: anywhere; }
h1 { font-size: 1.5rem; } h2 { font-size: 1.2rem; margin: 0; display: inline; }
h3 { font-size: 1.05rem; }
.scroll { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; margin: .5rem 0; font-size: .9rem; }
th, td { border: 1px solid #bbb; padding: .25rem .45rem; text-align: left; vertical-align: top;
         overflow-wrap: normal; }
#verdicts td, #verdicts th { white-space: nowrap; }
th { background: #f3f3f3; cursor: pointer; user-select: none; }
th.sorted-up::after { content: " \\25B2"; } th.sorted-down::after { content: " \\25BC"; }
td.pass { background: var(--pass); }
td.fail { background: var(--fail); font-weight: bold; border: 3px solid #000; }
td.na { background: var(--na); font-style: italic; }
details { border-top: 1px solid #ccc; padding: .4rem 0; }
summary { cursor: pointer; }
img { max-width: 100%; height: auto; }
pre { background: #f6f6f6; padding: .5rem; overflow-x: auto; white-space: pre-wrap; }
code { background: #f2f2f2; padding: 0 .15rem; }
.findings li { margin: .2rem 0; }
"""

# Sort a table by a header's column: numbers as numbers (their first number), else as text.
SCRIPT = """
function cellKey(row, i) {
  const text = row.cells[i] ? row.cells[i].textContent.trim() : "";
  const m = text.match(/^[A-Za-z/ ]*(-?[0-9][0-9.eE+-]*)/);
  const n = m ? parseFloat(m[1]) : NaN;
  return isNaN(n) ? [1, text.toLowerCase()] : [0, n];
}
document.querySelectorAll("table.sortable").forEach(function (table) {
  table.querySelectorAll("thead th").forEach(function (th, i) {
    th.addEventListener("click", function () {
      const up = !th.classList.contains("sorted-up");
      table.querySelectorAll("th").forEach(function (h) { h.classList.remove("sorted-up", "sorted-down"); });
      th.classList.add(up ? "sorted-up" : "sorted-down");
      const body = table.tBodies[0];
      const rows = Array.from(body.rows);
      rows.sort(function (a, b) {
        const x = cellKey(a, i), y = cellKey(b, i);
        const c = x[0] - y[0] || (x[1] < y[1] ? -1 : x[1] > y[1] ? 1 : 0);
        return up ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"""


@dataclass(frozen=True)
class Verdict:
    """One promise on one plant: ``pass``, ``fail`` or ``na``, its margin and robustness mark
    (formatted), or none where the plant has no run of it."""

    state: str
    margin: str = ""
    mark: str = ""


@dataclass(frozen=True)
class Promise:
    """A row of the verdict table: the paper's seed, the scenario and its section's anchor, the
    claim, and its verdict by plant."""

    seed: str
    scenario: str
    anchor: str
    claim: str
    cells: dict[str, Verdict]


def slug(heading: str) -> str:
    """The anchor of a heading, as the markdown report links it (lower case, spaces as dashes,
    letters, digits, dashes and underscores kept)."""
    text = heading.lower().replace(" ", "-")
    return "".join(ch for ch in text if ch.isalnum() or ch in "-_")


def _inline(text: str) -> str:
    """Escaped text with the report's inline markup: `code`, **bold**, *emphasis*, [a](link)."""
    out, pos = [], 0
    for m in re.finditer(
        r"`([^`]*)`|\*\*(.+?)\*\*|\[([^\]]+)\]\(([^)\s]+)\)|\*([^*\s][^*]*)\*", text
    ):
        out.append(html.escape(text[pos : m.start()]))
        code, bold, label, href, em = m.groups()
        if code is not None:
            out.append(f"<code>{html.escape(code)}</code>")
        elif bold is not None:
            out.append(f"<strong>{_inline(bold)}</strong>")
        elif label is not None:
            out.append(f'<a href="{html.escape(href, quote=True)}">{_inline(label)}</a>')
        else:
            out.append(f"<em>{_inline(em)}</em>")
        pos = m.end()
    out.append(html.escape(text[pos:]))
    return "".join(out)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _table(rows: list[str]) -> str:
    head, body = _cells(rows[0]), [_cells(r) for r in rows[2:]]
    th = "".join(f"<th>{_inline(c)}</th>" for c in head)
    trs = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in body)
    return (f'<div class="scroll"><table class="sortable"><thead><tr>{th}</tr></thead>'
            f"<tbody>{trs}</tbody></table></div>")  # fmt: skip


def markdown(lines: list[str]) -> str:
    """HTML of markdown lines (the report's subset)."""
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            out.append(f"<pre>{html.escape(chr(10).join(lines[i + 1 : j]))}</pre>")
            i = j + 1
        elif line.startswith("|"):
            j = i
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            out.append(_table(lines[i:j]))
            i = j
        elif m := re.match(r"(#{1,6}) (.*)", line):
            level = min(6, len(m.group(1)) + 1)  # within a section: one below its summary
            out.append(f'<h{level} id="{slug(m.group(2))}">{_inline(m.group(2))}</h{level}>')
            i += 1
        elif m := re.fullmatch(r"!\[([^\]]*)\]\(([^)]+)\)", line.strip()):
            alt, src = m.groups()
            out.append(f'<p><img src="{html.escape(src, quote=True)}" alt="{html.escape(alt)}" '
                       'loading="lazy"></p>')  # fmt: skip
            i += 1
        elif line.startswith(("- ", "* ")):
            items = []
            while i < len(lines) and lines[i].startswith(("- ", "* ", "  ")):
                if lines[i].startswith(("- ", "* ")):
                    items.append(lines[i][2:])
                else:
                    items[-1] += " " + lines[i].strip()
                i += 1
            out.append("<ul>" + "".join(f"<li>{_inline(x)}</li>" for x in items) + "</ul>")
        elif not line.strip():
            i += 1
        else:
            j = i
            while (
                j < len(lines)
                and lines[j].strip()
                and not lines[j].startswith(("|", "#", "```", "- ", "* ", "!["))
            ):
                j += 1
            out.append(f"<p>{_inline(' '.join(x.strip() for x in lines[i:j]))}</p>")
            i = max(j, i + 1)
    return "\n".join(out)


def sections(lines: list[str]) -> tuple[list[str], list[tuple[str, list[str]]]]:
    """The lines before the first ``## `` heading, and each ``## `` section: (heading, lines)."""
    head: list[str] = []
    out: list[tuple[str, list[str]]] = []
    for line in lines:
        if line.startswith("## "):
            out.append((line[3:], []))
        elif out:
            out[-1][1].append(line)
        else:
            head.append(line)
    return head, out


def first_sentence(lines: list[str]) -> str:
    """The first sentence of a section's first paragraph (its line in the findings)."""
    text = " ".join(next(
        (block for block in "\n".join(lines).split("\n\n")
         if block.strip() and not block.lstrip().startswith(("|", "!", "```", "#"))), ""
    ).split())  # fmt: skip
    m = re.match(r"(.+?[.])(\s|$)", text)
    sentence = m.group(1) if m else text
    return sentence if len(sentence) <= 240 else sentence[:239].rsplit(" ", 1)[0] + " ..."


def verdict_table(plants: list[str], promises: list[Promise]) -> str:
    """The table at the top: a row per promise, a column per plant."""
    head = "".join(f"<th>{html.escape(p)}</th>" for p in ("paper", "scenario", "promise", *plants))
    rows = []
    for p in promises:
        cells = [f"<td>{html.escape(p.seed)}</td>",
                 f'<td><a href="#{p.anchor}">{html.escape(p.scenario)}</a></td>',
                 f"<td><code>{html.escape(p.claim)}</code></td>"]  # fmt: skip
        for plant in plants:
            v = p.cells.get(plant)
            if v is None:
                cells.append('<td class="none">no run</td>')
                continue
            word = {"pass": "PASS", "fail": "FAIL", "na": "n/a"}[v.state]
            detail = " ".join(x for x in (v.margin, v.mark and f"({v.mark})") if x)
            cells.append(f'<td class="{v.state}" data-plant="{html.escape(plant)}">'
                         f"{word} {html.escape(detail)}</td>")  # fmt: skip
        rows.append('<tr class="promise">' + "".join(cells) + "</tr>")
    return (f'<div class="scroll"><table id="verdicts" class="sortable"><thead><tr>{head}</tr>'
            f"</thead><tbody>{''.join(rows)}</tbody></table></div>")  # fmt: skip


def write(path: Path, title: str, plants: list[str], promises: list[Promise], lines: list[str],
          scenarios: set[str]) -> None:  # fmt: skip
    """report.html at ``path``: the verdict table, the findings (every section but the
    scenarios' own and the verdict table's, a line each), then every section collapsed.

    Args:
        lines: the markdown report's lines; ``scenarios``: the headings of its scenario sections.
    """
    head, parts = sections(lines)
    findings = [
        f'<li><a href="#{slug(h)}">{_inline(h)}</a>: {_inline(first_sentence(body))}</li>'
        for h, body in parts
        if h not in scenarios and h != "Promises by plant"
    ]
    body = [
        f"<h1>{_inline(title)}</h1>",
        markdown([x for x in head if not x.startswith("# ")]),
        "<h2>Promises by plant</h2>",
        "<p>Each scenario's headline promises on each plant: the verdict of the file's seed's run, "
        "its margin (positive holds) and its robustness mark; the scenario links to its "
        "section.</p>",
        verdict_table(plants, promises),
        "<h2>Findings</h2>",
        '<ul class="findings">' + "".join(findings) + "</ul>" if findings else "<p>None.</p>",
        "<h2>Sections</h2>",
    ]
    for h, lines_ in parts:
        if h == "Promises by plant":  # the table at the top is it
            continue
        body.append(f'<details id="{slug(h)}"><summary><h2>{_inline(h)}</h2></summary>'
                    f"{markdown(lines_)}</details>")  # fmt: skip
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{html.escape(re.sub(r'[`*]', '', title))}</title><style>{STYLE}</style></head>"
        f"<body>{''.join(body)}<script>{SCRIPT}"
        # a link to a section opens it
        "function openTarget(){const d=document.getElementById(location.hash.slice(1));"
        "if(d&&d.tagName==='DETAILS'){d.open=true;}}"
        "window.addEventListener('hashchange',openTarget);openTarget();"
        # the page's own layout check: text never wider than the window (tables scroll inside)
        "window.addEventListener('load',function(){const w=document.documentElement.scrollWidth;"
        "if(w>window.innerWidth+1){console.error('report.html is wider than the window: '+w+' px');}});"
        "</script></body></html>\n"
    )
    path.write_text(page)
