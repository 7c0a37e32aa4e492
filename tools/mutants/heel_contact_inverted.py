"""The heel's contact test inverted: a heel counts as planted when it is high, not low."""
from _mutant import Mutant, main

MUTANT = Mutant(
    name="heel_contact_inverted",
    why="foot_contacts plants a heel above CONTACT_ON_HEIGHT instead of below it",
    file="engine/motion/contacts.py",
    old="(h_heel < CONTACT_ON_HEIGHT) & (v_heel < CONTACT_ON_SPEED)",
    new="(h_heel > CONTACT_ON_HEIGHT) & (v_heel < CONTACT_ON_SPEED)",
    tests=["tests/test_contacts.py::test_a_foot_on_its_heel_is_planted_and_a_foot_held_still_in_the_air_is_not"],
)

if __name__ == "__main__":
    main(MUTANT)
