"""``ptc paper``: the paper's experimental claims, regenerated on this emulation and judged.

``claims`` (the verdict rules, pure functions of measured numbers), ``runs`` (what is run,
through the library functions of the other commands), ``table`` (the rows), ``report``
(report.html, report.md, claims.json) and ``command`` (the command line).
"""
