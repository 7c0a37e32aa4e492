"""Relevance-feedback search over the library's segments (SPEC §4).

Owns: ``session`` (``SearchSession``: pages, marks, eq. 1 and its guided
variants), ``guided`` (the focus and "not like this" weighting), ``similarity``
(``Sim`` and ``D`` under the "moves" and Eros measures) and ``kernel`` (the
compiled inner loop of "moves" for large libraries).

May import: the base modules and ``engine.library`` (the features it compares).
"""
