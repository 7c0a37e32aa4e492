"""A plural message called without its count: the import result then reads "%n places"."""
from _mutant import Mutant, main

MUTANT = Mutant(
    name="plural_without_count",
    why="the import result's \"%n places\" is translated without its n",
    file="app/views/import_result.py",
    old='i18n.tr("%n places", None, len(paths))',
    new='i18n.tr("%n places")',
    tests=["tests/test_i18n.py::test_every_plural_message_is_given_its_count"],
)

if __name__ == "__main__":
    main(MUTANT)
