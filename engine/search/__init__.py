"""Relevance-feedback search over the library's segments (SPEC §4).

Owns: ``session`` (``SearchSession``: pages, marks, eq. 1 and its guided
variants), ``guided`` (the focus and "not like this" weighting), ``similarity``
(``Sim`` and ``D`` under the "moves" and Eros measures), ``kernel`` (the
compiled inner loop of "moves" for large libraries), ``prepared`` (the slot
where a press's columns wait, computed ahead), ``pages`` (``SearchPages``:
the live search of each bar, pressed without JSON, saved on request),
``move_map`` (every segment on a plane, Sim's neighbours kept near; stored
with the library), ``map_neighbours`` (each segment's nearest moves, and the
map's measure), ``map_refine`` (the layout's last step), ``map_update`` (new
takes on a stored map, refined) and ``map_press`` (a page from a region of the map, and the
search's preference the map shows).

May import: the base modules and ``engine.library`` (the features it compares).
"""
