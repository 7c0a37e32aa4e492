"""Relevance-feedback search over the library's segments (SPEC §4).

Owns: ``session`` (``SearchSession``: pages, marks, eq. 1 and its guided
variants), ``guided`` (the focus and "not like this" weighting), ``similarity``
(``Sim`` and ``D`` under the "moves" and Eros measures), ``kernel`` (the
compiled inner loop of "moves" for large libraries), ``prepared`` (the slot
where a press's columns wait, computed ahead) and ``pages`` (``SearchPages``:
the live search of each bar, pressed without JSON, saved on request).

May import: the base modules and ``engine.library`` (the features it compares).
"""
