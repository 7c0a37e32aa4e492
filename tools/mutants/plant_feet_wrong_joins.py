"""The foot lock given the wrong joins: the natural-successor boundaries instead of the jumps between takes."""
from _mutant import Mutant, main

MUTANT = Mutant(
    name="plant_feet_wrong_joins",
    why="_plant_feet passes the natural-successor boundaries to lock_feet as its joins",
    file="engine/dance/compose.py",
    old="joins = [int(starts[b]) for b in range(1, len(piece_contacts)) if not natural[b - 1]]",
    new="joins = [int(starts[b]) for b in range(1, len(piece_contacts)) if natural[b - 1]]",
    tests=["tests/test_contacts.py::test_a_contact_across_a_jump_between_takes_is_split_and_reaches_the_new_stance"],
)

if __name__ == "__main__":
    main(MUTANT)
