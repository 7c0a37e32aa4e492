"""Experiments that measure the method, run by ``furitsuke experiment …``.

- ``figure4``: the paper's §4.1 experiment (diversity of pages against searches).
- ``connectivity``: the paper's §4.2 experiment (high- against low-connectivity
  dances, their join figures).
- ``taste``: simulated creators looking for one move, judged by an eye that is
  not the search's own ``Sim`` (SPEC §4, beyond the paper).
- ``style``: simulated creators who want a kind of movement (a routine, a
  folder of takes): do its moves reach the pages, and do the pages then stay
  on it? (issue 25)

May import: any domain package of the engine (not ``engine.cli`` or ``engine.demo``).
"""
