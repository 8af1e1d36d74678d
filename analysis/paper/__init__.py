"""The paper itself: its published values, its findings, and the reproduction beside them.

``published`` holds the values of Tables 1-11 typed in once (checked against the paper's text
by the tests); ``findings`` holds each finding of the paper once, as a keyword record whose check
is a function of the tables, run on the published tables and on the reproduced ones alike;
``comparison`` reads the reproduced tables (``figures/``, ``build/results``) into the paper's
layout and puts every published cell and finding beside the reproduced one.
"""

from analysis._lazy import lazy_exports

_PUBLIC = {
    **{name: "analysis.paper.findings" for name in ("FINDINGS", "Finding", "evaluate", "finding",
                                                     "published_tables", "recommendation_table")},
    **{name: "analysis.paper.comparison" for name in ("compare_all", "findings_check", "reproduced_tables")},
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _PUBLIC, globals())
