"""`doe report`: the HTML / PDF report of a study, with its tables and best.json."""

from __future__ import annotations

import click

from ..core.study import load_study


def _formats(ctx, param, value: str) -> tuple[str, ...]:
    from analysis.report import FORMATS

    chosen = tuple(dict.fromkeys(part.strip().lower() for part in value.split(",") if part.strip()))
    bad = [f for f in chosen if f not in FORMATS]
    if bad or not chosen:
        raise click.BadParameter(f"'{bad[0] if bad else value}' is not a format; choose from "
                                 f"{', '.join(FORMATS)} (comma-separated)")
    return chosen


@click.command()
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="folder to write into (default: OUTPUT/report)")
@click.option("--format", "formats", default="html,pdf", show_default=True, callback=_formats,
              help="html, pdf or both, comma-separated")
@click.option("--pdf", "pdf_part", type=click.Choice(["full", "summary"]), default="full",
              show_default=True, help="the whole report, or only its summary pages")
@click.option("--no-cache", is_flag=True,
              help="fit every analysis anew (default: reuse the fits of earlier reports whose "
                   "analysis and results have not changed)")
def report(study, out, formats, pdf_part, no_cache):
    """Write report.html, report.pdf, tables/*.csv and best.json for a study (also while it is
    still running: the report covers the finished runs and says how many are pending)."""
    from pathlib import Path

    from analysis.report import from_study, write_report
    from analysis.report.cache import ResultCache
    from analysis.report.status import progress

    from ..core.paths import REPORT, inside

    loaded = load_study(study)
    target = Path(out) if out else inside(loaded.output, REPORT)
    data = from_study(loaded)
    cache = None if no_cache else ResultCache()
    written = write_report(data, target, formats, pdf=pdf_part, cache=cache)
    click.echo(f"{loaded.name}: {progress(data.table).sentence()}")
    for kind in ("html", "pdf", "tables", "best"):
        if kind in written:
            click.echo(f"  {kind:<6} {written[kind]}" + (_pages(written.pages)
                                                          if kind == "pdf" else ""))
    if cache is not None:
        click.echo(f"  fits   {written.reused} reused from earlier reports, "
                   f"{written.computed} computed")
    if out:  # not where `doe reconstruct` looks by default
        click.echo(f"Final model from it: doe reconstruct {study} --best {written['best']}")


def _pages(pages: dict) -> str:
    parts = ", ".join(f"{part} {pages[part]}" for part in ("summary", "body", "appendix")
                      if pages.get(part))
    return f"  ({pages.get('total', 0)} pages: {parts})" if parts else ""


COMMANDS = [report]
