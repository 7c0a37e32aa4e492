"""The "moves" signature loses the √2 on its harmonics: the mean pose then outweighs the movement."""
from _mutant import Mutant, main

MUTANT = Mutant(
    name="signature_sqrt2",
    why="trajectory_signature drops the ×√2 of its harmonics",
    file="engine/library/signatures.py",
    old="(np.sqrt(2.0) * np.stack([spec[1:].real, spec[1:].imag], axis=1))",
    new="(np.stack([spec[1:].real, spec[1:].imag], axis=1))",
    tests=["tests/test_signatures.py"],
)

if __name__ == "__main__":
    main(MUTANT)
