"""Writing tables (CSV + Markdown) and figures (PNG + PDF), atomically and reproducibly.

Tables are sorted by the caller and floats rounded here (``decimals``) so that two runs
give byte-identical files; figures are written without creation dates.  Every file is
written to a temporary name and renamed, so a failed run leaves the previous result.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis.atomic import atomic_write
from analysis.study.stats import to_markdown

#: Decimals kept in CSV tables (the paper prints 2-3).
CSV_DECIMALS = 6


def write_table(frame: pd.DataFrame, name: str, figures_dir: str | Path, *, markdown: pd.DataFrame | None = None,
                title: str | None = None, decimals: int = CSV_DECIMALS,
                with_markdown: bool = True, notes=()) -> tuple[Path, Path | None]:
    """Write ``<figures_dir>/<name>.csv`` (values) and ``<name>.md`` (formatted for reading).

    Parameters
    ----------
    frame
        The table's values (tidy or wide); floats are rounded to ``decimals``.
    markdown
        The human-readable version (e.g. ``mean ± sd`` strings laid out like the paper);
        defaults to ``frame``.
    title
        A heading for the Markdown file.
    with_markdown
        Also write the Markdown file (not for large tidy result tables).
    notes
        Sentences appended to the Markdown file under the table (a "Notes" list), e.g. why a
        cell is not computable; none by default.
    """
    figures_dir = Path(figures_dir)
    rounded = frame.copy()
    for column in rounded.columns:
        if pd.api.types.is_float_dtype(rounded[column]):
            rounded[column] = rounded[column].round(decimals)
    csv_path = atomic_write(figures_dir / f"{name}.csv",
                       lambda tmp: rounded.to_csv(tmp, index=False, lineterminator="\n"))
    if not with_markdown:
        return csv_path, None
    text = (f"# {title}\n\n" if title else "") + to_markdown(rounded if markdown is None else markdown)
    if notes:
        text += "\nNotes:\n\n" + "".join(f"- {note}\n" for note in notes)
    md_path = atomic_write(figures_dir / f"{name}.md", lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return csv_path, md_path


def save_figure(figure, name: str, figures_dir: str | Path, *, dpi: int = 150) -> tuple[Path, Path]:
    """Save ``<name>.png`` and ``<name>.pdf`` without volatile metadata."""
    figures_dir = Path(figures_dir)
    png = atomic_write(figures_dir / f"{name}.png",
                  lambda tmp: figure.savefig(tmp, format="png", dpi=dpi, metadata={"Software": None}))
    pdf = atomic_write(figures_dir / f"{name}.pdf",
                  lambda tmp: figure.savefig(tmp, format="pdf", metadata={"CreationDate": None, "Producer": None,
                                                                          "Creator": None}))
    return png, pdf


def write_text(text: str, name: str, figures_dir: str | Path) -> Path:
    """Write ``<figures_dir>/<name>.md`` (generated prose, e.g. the reproduction summary), atomically.

    Parameters
    ----------
    text
        The Markdown text.
    name
        File stem.
    figures_dir
        Output folder.

    Returns
    -------
    Path
        The file written.
    """
    return atomic_write(Path(figures_dir) / f"{name}.md", lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def rounded(frame: pd.DataFrame, decimals: int = 3) -> pd.DataFrame:
    """A copy with float columns rounded (for display in notebooks, compared by nbval)."""
    out = frame.copy()
    for column in out.columns:
        if pd.api.types.is_float_dtype(out[column]):
            out[column] = out[column].round(decimals)
    return out


__all__ = ["CSV_DECIMALS", "rounded", "save_figure", "write_table", "write_text"]
