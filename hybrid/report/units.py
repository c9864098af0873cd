"""What a metric's number is, as the report shows it: read from the metric catalogue (:mod:`hybrid.core.metrics`).

The page and the summary show a share in %, every chart's axis names the
unit, a Pareto front knows which way is better, and docs/design.md lists the
catalogue (:func:`catalogue_markdown`, spliced in between its markers by
``python -m hybrid.report.units docs/design.md``). A metric the catalogue
does not know (a report written before it was declared) is shown by its
bare name.
"""

import sys
from pathlib import Path

from hybrid.core import metrics as catalogue
from hybrid.core.metrics import HIGHER, NEARER_ZERO


def is_fraction(name: str) -> bool:
    """True for a metric that is a share, in [0, 1]."""
    metric = catalogue.find(name)
    return metric is not None and metric.is_share


def is_d(name: str) -> bool:
    """True for a statistic of the sampling-error metric d (in texels per pixel: shown to 3 digits)."""
    metric = catalogue.find(name)
    return metric is not None and metric.unit == catalogue.D_UNIT


def axis_label(name: str) -> str:
    """A metric's name with its unit, for a chart's axis: ``misclassified, share of receivers``."""
    metric = catalogue.find(name)
    if metric is None:
        return name
    return f"{name}, share of {metric.region}" if metric.is_share else f"{name}, {metric.unit}"


def badness(name: str, value: float) -> float:
    """``value`` turned so that lower is better (a Pareto front minimises it): negated where higher is better, its size where nearer zero is."""
    better = getattr(catalogue.find(name), "better", None)
    return -value if better == HIGHER else abs(value) if better == NEARER_ZERO else value


def catalogue_markdown() -> str:
    """The catalogue as docs/design.md lists it: a table of the metrics (a family on one line), then one of the region suffixes."""
    rows = ["| metric | unit | better | region | definition |", "| --- | --- | --- | --- | --- |"]
    for root, members in _families().items():
        head = catalogue.CATALOGUE[root]
        names = ", ".join(f"`{m.name}`" for m in members)
        region = "by suffix, below" if len(members) > 1 else head.region
        unit = "share, shown in %" if head.is_share else head.unit
        rows.append(_row(names, unit, head.better or "—", region, head.definition))
    suffixes = ["| suffix | region |", "| --- | --- |"]
    suffixes += [_row(f"`{suffix}`" if suffix else "(none)", words) for suffix, words in catalogue.family_regions().items()]
    return "\n".join(rows) + "\n\n" + "\n".join(suffixes) + "\n"


def _row(*cells: str) -> str:
    return "| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |"  # a bar inside a cell would end it


BEGIN = "<!-- the metric catalogue, generated: python -m hybrid.report.units docs/design.md -->"
END = "<!-- end of the metric catalogue -->"


def splice(text: str) -> str:
    """``text`` (docs/design.md) with :func:`catalogue_markdown` between its :data:`BEGIN` and :data:`END` lines."""
    head, found, rest = text.partition(BEGIN + "\n")
    _, ended, tail = rest.partition(END + "\n")
    if not (found and ended):
        raise ValueError(f"the text lacks the lines {BEGIN!r} and {END!r}")
    return f"{head}{BEGIN}\n\n{catalogue_markdown()}\n{END}\n{tail}"  # blank lines: a table right after a comment may not render


def _families() -> dict[str, list]:
    """{family root: its metrics}, in the catalogue's order."""
    families: dict[str, list] = {}
    for metric in catalogue.CATALOGUE.values():
        families.setdefault(metric.root, []).append(metric)
    return families


if __name__ == "__main__":
    path = Path(sys.argv[1])
    path.write_text(splice(path.read_text(encoding="utf-8")), encoding="utf-8")
