"""Every tracked beat 50 ms late: inside the old 70 ms window, so it passed but for a 3 ms margin."""
from _mutant import Mutant, main

MUTANT = Mutant(
    name="beats_50ms_late",
    why="_refine places every beat 50 ms after its onset peak",
    file="engine/music/beat_tracking.py",
    old="t = (k + np.clip(off, -0.5, 0.5)) * FRAME - ONSET_LAG",
    new="t = (k + np.clip(off, -0.5, 0.5)) * FRAME - ONSET_LAG + 0.05",
    tests=["tests/test_song.py::test_known_beats_and_first_downbeat"],
)

if __name__ == "__main__":
    main(MUTANT)
