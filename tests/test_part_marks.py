"""Marks by body part (issue 25 item 4): a Good or Not like this mark on the arms and
upper body, or on the legs and hips, weighs ``Sim`` on that part's links only."""
from __future__ import annotations

import json
import re
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.errors import InputError
from engine.library.features import BODY_PARTS, LINKS, PART_LINKS, PART_POSITIONS
from engine.search import similarity as simmod
from engine.search.session import SearchSession
from test_search import synthetic_library


def arms_legs_move(arms: int, legs: int, seed: int, seconds=8.0, fps=30.0, bpm=120.0):
    """A canonical take whose arms do figure ``arms`` and whose legs do figure
    ``legs`` (three of each), with a little per-take amplitude and phase."""
    from engine.motion.skeleton import CANONICAL, J, Motion

    rng = np.random.default_rng(seed)
    n = int(seconds * fps)
    t = np.arange(n) / fps
    w = 2 * np.pi * bpm / 60.0 / 2
    amp, ph = 1.0 + 0.1 * rng.standard_normal(), 0.2 * rng.standard_normal()
    s, bend = np.sin(w * t + ph), (1 + np.sin(2 * w * t + ph)) / 2
    turn: dict[str, np.ndarray] = {}

    def put(joint, axis, angle):
        turn[joint] = turn.get(joint, 0) + np.outer(np.broadcast_to(angle, t.shape), axis)

    if arms == 0:  # arms up and down at the sides
        put("LeftArm", [0, 0, 1], amp * (-1.0 + 0.7 * s))
        put("RightArm", [0, 0, 1], amp * (1.0 - 0.7 * s))
    elif arms == 1:  # arms out, forearms bending
        put("LeftArm", [0, 0, 1], -1.3)
        put("RightArm", [0, 0, 1], 1.3)
        put("LeftForeArm", [0, 1, 0], 1.8 * amp * bend)
        put("RightForeArm", [0, 1, 0], -1.8 * amp * bend)
    else:  # arms swinging forward and back
        put("LeftArm", [1, 0, 0], 0.9 * amp * s)
        put("RightArm", [1, 0, 0], -0.9 * amp * s)
    if legs == 0:  # knee bends
        for side in ("Left", "Right"):
            put(side + "UpLeg", [1, 0, 0], -0.6 * amp * bend)
            put(side + "Leg", [1, 0, 0], 1.0 * amp * bend)
    elif legs == 1:  # steps, one leg then the other
        for side, sign in (("Left", 1), ("Right", -1)):
            lift = np.clip(sign * s, 0, None)
            put(side + "UpLeg", [1, 0, 0], -0.8 * amp * lift)
            put(side + "Leg", [1, 0, 0], 1.1 * amp * lift)
    else:  # legs lifted sideways
        put("LeftUpLeg", [0, 0, 1], -0.5 * amp * np.clip(s, 0, None))
        put("RightUpLeg", [0, 0, 1], 0.5 * amp * np.clip(-s, 0, None))
    rot = np.zeros((n, CANONICAL.n_joints, 4))
    rot[..., 3] = 1.0
    for joint, v in turn.items():
        rot[:, J[joint]] = Rotation.from_rotvec(v).as_quat()
    root = np.zeros((n, 3))
    root[:, 1] = 0.95 + 0.03 * np.sin(2 * w * t)
    return Motion(CANONICAL, root, rot, fps)


@pytest.fixture(scope="module")
def arms_legs_library(tmp_path_factory):
    """Nine figures (3 arm figures × 3 leg figures), two takes each: ``(lib, kind)``
    with ``kind[row] = (arms, legs)``."""
    from engine.library.store import Library

    lib = Library.open(tmp_path_factory.mktemp("parts") / "lib.sqlite")
    for a in range(3):
        for leg in range(3):
            for rep in range(2):
                lib.add_take(arms_legs_move(a, leg, seed=10 * a + 3 * leg + rep), f"/gen/a{a}-l{leg}-{rep}.bvh",
                             bpm=120.0, first_beat=0.0, mirror=False)
    kind = [tuple(int(x) for x in re.search(r"a(\d)-l(\d)", s.source_path).groups()) for s in lib.segments]
    yield lib, kind
    lib.close()


def _mean_by(values, kind, want):
    return float(np.mean([v for v, k in zip(values, kind) if want(k)]))


def test_the_parts_split_the_links():
    upper, lower = set(PART_LINKS["upper"].tolist()), set(PART_LINKS["lower"].tolist())
    assert upper | lower == set(range(len(LINKS))) and not upper & lower
    assert {LINKS[i][1] for i in lower} == {"LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot"}
    assert "LeftHand" in {LINKS[i][1] for i in upper} and "Head" in {LINKS[i][1] for i in upper}


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("part", ["upper", "lower"])
def test_part_sim_is_sim_of_the_part_joint_positions(part, compiled, monkeypatch):
    """Sim on a part equals the "moves" measure (at ``PART_SIGMA``) of the
    signatures mapped to the part's joint positions relative to the hips and
    scaled to unit length, numpy and compiled kernel alike; only the part's
    links enter it."""
    if compiled:
        monkeypatch.setattr(simmod, "KERNEL_ROWS", 64)
    lib = synthetic_library(300, seed=3, clusters=4)
    f = lib.features
    m = PART_POSITIONS[part]
    assert not m[:, np.isin(np.arange(m.shape[1]) // 3, PART_LINKS[part], invert=True)].any()
    pos = (f.traj.reshape(300, -1, simmod.TRAJ_POSE_DIM) @ m.T).reshape(300, -1)
    pos /= np.linalg.norm(pos, axis=1, keepdims=True)
    cut = SimpleNamespace(traj=np.zeros((300, simmod.TRAJ_DIM), np.float32))  # each block padded to 48 numbers
    blocks = pos.reshape(300, -1, len(m))
    cut.traj.reshape(300, -1, simmod.TRAJ_POSE_DIM)[:, :, :len(m)] = blocks
    rows = [0, 7, 150, 299]
    # exp(-(1 - c) / σ) at the part's σ
    want = simmod.similarity_rows(cut, rows, "moves", compiled=compiled) ** (simmod.MOVES_SIGMA / simmod.PART_SIGMA)
    got = simmod.similarity_rows(f, rows, "moves", part=part, compiled=compiled)
    np.testing.assert_allclose(got, want, atol=2e-6)
    assert np.all(got[rows, np.arange(len(rows))] == 1.0)
    whole = simmod.similarity_rows(f, rows, "moves", part="whole", compiled=compiled)
    np.testing.assert_array_equal(whole, simmod.similarity_rows(f, rows, "moves", compiled=compiled))
    np.testing.assert_allclose(simmod.similarity_matrix(f, [5, 150], rows, "moves", part=part, compiled=compiled),
                               got[[5, 150]], atol=2e-6)
    eros = simmod.similarity_rows(f, rows, "eros", part=part)
    np.testing.assert_allclose(simmod.similarity_matrix(f, [5, 150], rows, "eros", part=part), eros[[5, 150]],
                               atol=2e-6)
    assert eros.shape == (300, 4) and eros.min() >= 0.0 and eros.max() <= 1.0
    with pytest.raises(ValueError):
        simmod.similarity_rows(f, rows, "moves", part="feet")


def test_a_hand_is_where_its_chain_puts_it():
    """The upper part's position map puts a hand where the hips-to-hand chain of
    bones puts it on the canonical figure at rest (up to the map's one scale)."""
    from engine.library.features import LINK_WEIGHTS, N_LINKS, body_frame_link_dirs
    from engine.motion.skeleton import CANONICAL, J, Motion

    rest = CANONICAL.rest_positions()
    m = PART_POSITIONS["upper"]
    ends = [LINKS[i][1] for i in PART_LINKS["upper"]]
    rot = np.zeros((1, CANONICAL.n_joints, 4))
    rot[..., 3] = 1.0
    dirs = body_frame_link_dirs(Motion(CANONICAL, np.zeros((1, 3)), rot, 30.0))[0]  # (L, 3) unit
    block = (dirs * np.sqrt(LINK_WEIGHTS)[:, None]).reshape(3 * N_LINKS)
    got = (m @ block).reshape(len(ends), 3)
    want = np.array([rest[J[e]] - rest[J["Hips"]] for e in ends])
    scale = np.linalg.norm(got) / np.linalg.norm(want)
    np.testing.assert_allclose(got, want * scale, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(m, 2), 1.0)


@pytest.mark.parametrize("focus", ["paper", "quick"])
def test_a_part_mark_ranks_by_that_part(arms_legs_library, focus):
    """Two moves that share their arms but differ in their legs: a mark on the
    upper body ranks the same arms first, one on the legs the same legs."""
    lib, kind = arms_legs_library
    ids = np.asarray(lib.ids)
    mark = next(r for r, k in enumerate(kind) if k == (0, 0))
    same_arms = lambda k: k[0] == 0 and k[1] != 0  # noqa: E731
    same_legs = lambda k: k[1] == 0 and k[0] != 0  # noqa: E731
    scores = {}
    for part in BODY_PARTS:
        s = SearchSession(lib, 0.5, focus=focus)
        s.first_page()
        page = s.search(good=[int(ids[mark])], parts={int(ids[mark]): part})
        v = s.running_vectors()
        # the score that ranks the next page: eq. 1's max Sim to the Good marks, or the guided plausibility
        score = v["max_sim_l"] if focus == "paper" else -v["evidence"]
        scores[part] = (_mean_by(score, kind, same_arms), _mean_by(score, kind, same_legs))
        if focus == "paper":
            np.testing.assert_array_equal(
                v["max_sim_l"], simmod.similarity_rows(lib.features, [mark], "moves", part=part)[:, 0])
        if part == "upper" and focus == "quick":
            assert all(kind[r][0] == 0 for r in s.rows_of(page)), [kind[r] for r in s.rows_of(page)]
        assert s.parts == ({} if part == "whole" else {int(ids[mark]): part})
    assert scores["upper"][0] > scores["upper"][1]
    assert scores["lower"][1] > scores["lower"][0]


@pytest.mark.parametrize("focus", ["paper", "quick"])
def test_part_marks_survive_json_and_a_state_without_them_reads_as_whole_body(focus):
    lib = synthetic_library(400, seed=5, clusters=6)
    s = SearchSession(lib, 0.4, focus=focus)
    p0 = s.first_page()
    p1 = s.search(good=[p0[0], p0[1]], bad=[p0[2]], parts={p0[0]: "upper", p0[2]: "lower"})
    s.search(good=[p1[0]], unmark=[p0[1]], parts={p1[0]: "lower"})
    state = json.loads(json.dumps(s.to_json()))
    assert sorted(map(tuple, state["parts"])) == sorted([(p0[0], "upper"), (p0[2], "lower"), (p1[0], "lower")])
    back = SearchSession.from_json(state, lib)
    assert back.parts == s.parts
    for name, v in s.running_vectors().items():
        np.testing.assert_array_equal(v, back.running_vectors()[name], err_msg=name)
    assert back.search() == s.copy().search()
    # A state of a program before body parts has no "parts" anywhere: every mark on the whole body.
    whole = SearchSession(lib, 0.4, focus=focus)
    q0 = whole.first_page()
    q1 = whole.search(good=[q0[0], q0[1]], bad=[q0[2]])
    whole.search(good=[q1[0]], unmark=[q0[1]])
    old = json.loads(json.dumps(whole.to_json()))
    assert old.pop("parts") == [] and not any("parts" in h for h in old["history"])
    again = SearchSession.from_json(old, lib)
    assert again.parts == {}
    for name, v in whole.running_vectors().items():
        np.testing.assert_array_equal(v, again.running_vectors()[name], err_msg=name)
    bad = json.loads(json.dumps(state))
    bad["history"][1]["parts"] = [[p0[0], "feet"]]
    with pytest.raises(InputError):
        SearchSession.from_json(bad, lib)


def test_marking_a_move_again_on_another_part_changes_its_part():
    lib = synthetic_library(300, seed=2, clusters=5)
    s = SearchSession(lib, 0.5, focus="paper")
    p0 = s.first_page()
    s.search(good=[p0[0]], parts={p0[0]: "upper"})
    s.search(good=[p0[0]], parts={p0[0]: "lower"})
    assert s.good == [p0[0]] and s.parts == {p0[0]: "lower"}
    row = s.rows_of([p0[0]])
    np.testing.assert_array_equal(s.running_vectors()["max_sim_l"],
                                  simmod.similarity_rows(lib.features, row, "moves", part="lower")[:, 0])
    s.search(good=[p0[0]])  # back on the whole body
    assert s.parts == {}
    np.testing.assert_array_equal(s.running_vectors()["max_sim_l"],
                                  simmod.similarity_rows(lib.features, row, "moves")[:, 0])


def test_the_upper_body_creator_judges_only_the_arms_and_upper_body(arms_legs_library):
    """``experiment taste``'s upper-body eye: moves with the same arms and other legs
    look alike to it, not to the whole-body eye; its arms report like the others."""
    from engine.experiments.taste import EYE_JOINTS, UPPER_BODY_ARMS, UPPER_EYE_JOINTS, Eye, run_taste

    lib, kind = arms_legs_library
    assert not {"LeftLeg", "RightLeg", "LeftFoot", "RightFoot"} & set(UPPER_EYE_JOINTS)
    whole, upper = Eye(lib), Eye(lib, joints=UPPER_EYE_JOINTS)
    assert whole.joints == EYE_JOINTS
    a = next(r for r, k in enumerate(kind) if k == (0, 0))
    same_arms = [r for r, k in enumerate(kind) if k[0] == 0 and k[1] != 0]
    other_arms = [r for r, k in enumerate(kind) if k[0] != 0 and k[1] == 0]
    assert upper.dist[a, same_arms].max() < upper.dist[a, other_arms].min()
    assert whole.dist[a, same_arms].mean() > 4 * upper.dist[a, same_arms].mean()  # the legs differ: the whole eye sees it
    out = run_taste(lib, sessions=6, searches=2, seed=1, eye=whole, upper_eye=upper)
    assert tuple(out["upper_body"]) == UPPER_BODY_ARMS
    for arm in out["upper_body"].values():
        assert len(arm["success_at"]) == 3 and all(x <= y for x, y in zip(arm["success_at"], arm["success_at"][1:]))
    assert "upper_body" not in run_taste(lib, sessions=2, searches=1, eye=whole, upper_body=False)


@pytest.mark.parametrize("kernel", [False, True])
def test_a_prepared_part_press_is_bit_identical_and_folds_no_page_column_itself(kernel, monkeypatch):
    """``prepare_search(parts=...)`` computes the page's columns on the parts its
    marks are on; the press then computes none of them, and gives the cold press's bits."""
    from engine.search import session as search

    if kernel:
        monkeypatch.setattr(simmod, "KERNEL_ROWS", 64)
    lib = synthetic_library(500, seed=4, clusters=6)
    cold = SearchSession(lib, 0.3, focus="quick")
    page = cold.first_page()
    warm = cold.copy()
    warm.columns = type(cold.columns)()  # a slot of its own: the cold press must not find these
    assert warm.prepare_search(parts={"upper"})
    assert not warm.prepare_search(parts={"upper"})  # already there
    real, asked = search.similarity_rows, []
    monkeypatch.setattr(search, "similarity_rows",
                        lambda f, rows, *a, **k: asked.append((list(rows), k.get("part"))) or real(f, rows, *a, **k))
    marks = dict(good=[page[0]], bad=[page[1]], parts={page[0]: "upper"})
    got = warm.search(**marks)
    assert asked == []  # every column the press folds was prepared
    assert cold.search(**marks) == got
    assert ([int(r) for r in cold.rows_of(page)], "upper") in [([int(r) for r in rows], part) for rows, part in asked]
    for name, v in cold.running_vectors().items():
        np.testing.assert_array_equal(v, warm.running_vectors()[name], err_msg=name)
    assert warm.columns.holding == 0


def test_a_page_after_marks_on_one_part_covers_on_that_part(arms_legs_library, monkeypatch):
    """Guided pages cover the plausible moves on the part every Good mark is on;
    with marks on two parts, or none, on the whole body."""
    from engine.search import guided_page
    from engine.search.mark_columns import cover_part

    assert cover_part([1, 2], {1: "upper", 2: "upper"}) == "upper"
    assert cover_part([1, 2], {1: "upper"}) == "whole"
    assert cover_part([1, 2], {1: "upper", 2: "lower"}) == "whole"
    assert cover_part([], {}) == "whole"
    lib, _ = arms_legs_library
    seen = []
    real = guided_page.similarity_matrix

    def spy(feats, a, b, measure="eros", *, compiled=True, part="whole"):
        seen.append(part)
        return real(feats, a, b, measure, compiled=compiled, part=part)

    monkeypatch.setattr(guided_page, "similarity_matrix", spy)
    s = SearchSession(lib, 0.5)
    page = s.first_page()
    s.search(good=[page[0]], parts={page[0]: "upper"})
    s.search(good=[s.page[0]], parts={s.page[0]: "upper"})
    s.search(good=[s.page[0]])  # now one whole-body mark among the upper ones
    s.something_different()
    # a page after upper marks also compares its candidates with what was shown, on the part (engine.search.near_page),
    # and ranks them by the part's choice utility, which weighs the whole body's Sim in weakly (docs/decisions/037)
    after_upper = ["upper", "upper", "whole", "whole"]
    assert seen == ["whole", *after_upper, *after_upper, "whole", "whole"]


def test_only_pages_after_marks_on_one_part_pick_by_the_nearest(arms_legs_library, monkeypatch):
    """Marks all on one part: the page is :func:`engine.search.near_page.pick_near_page`'s, against
    every move shown so far; whole-body marks (and marks on two parts) keep the guided coverage."""
    from engine.search import guided, near_page

    lib, _ = arms_legs_library
    used = []
    real_near, real_cover = near_page.pick_near_page, guided.pick_page

    def near(sims, shown, *a, **k):
        used.append(("near", shown.shape[1]))
        return real_near(sims, shown, *a, **k)

    def cover(*a, **k):
        used.append(("cover", None))
        return real_cover(*a, **k)

    monkeypatch.setattr(near_page, "pick_near_page", near)
    monkeypatch.setattr(guided, "pick_page", cover)
    s = SearchSession(lib, 0.5)
    page = s.first_page()
    s.search(good=[page[0]], parts={page[0]: "upper"})
    s.search(good=[s.page[1]], parts={s.page[1]: "upper"})
    s.search(good=[s.page[0]], parts={s.page[0]: "lower"})
    w = SearchSession(lib, 0.5)
    w.search(good=[w.first_page()[0]])
    assert used == [("near", 6), ("near", 12), ("cover", None), ("cover", None)]
