"""The model factory: (2) from (1), the Kalman-filter model (8) and its variants."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from sea_codegen import model as m
from sea_codegen.errata.compare import default_sampler
from tests import _numeric as num


def test_plant_matrices_match_hand_written_numeric_model() -> None:
    rng = np.random.default_rng(0)
    pm = m.plant_model()
    for _ in range(5):
        point = default_sampler(rng)
        ref = num.plant(point)
        for name in ("A", "B", "B_f", "C", "D_f"):
            got = np.array(getattr(pm, name).subs(point), dtype=float)
            assert num.rel(got, ref[name]) < 1e-12 or np.allclose(got, ref[name], rtol=1e-12)


def test_gravity_enters_both_masses_and_the_acceleration() -> None:
    pm = m.plant_model()
    assert pm.B_g == sp.Matrix([-1, 0, -1, 0])
    assert pm.D_g == sp.Matrix([0, -1])


VARIANTS = [
    (fo, acc, g)
    for fo in (0, 1)
    for acc in ("delta", "load")
    for g in ("input", "state", "none")
]
UNOBSERVABLE = {(0, "delta", "state"), (1, "delta", "state"), (1, "load", "state")}


def _observability_rank(aug: m.AugmentedModel) -> int:
    point = m.param_subs({"M_m": 1.793, "B_m": 2.008, "M_l": 0.445, "B_l": 4.933, "k": 3858.0})
    A = np.array(aug.A_e.subs(point), dtype=float)
    C = np.array(aug.C_e.subs(point), dtype=float)
    n = A.shape[0]
    return int(np.linalg.matrix_rank(np.vstack([C @ np.linalg.matrix_power(A, i)
                                                for i in range(n)])))


@pytest.mark.parametrize(("force_order", "accelerometer", "gravity"), VARIANTS)
def test_augmented_variants_observable_or_refused(
    force_order: int, accelerometer: str, gravity: str
) -> None:
    key = (force_order, accelerometer, gravity)
    if key in UNOBSERVABLE:
        with pytest.raises(ValueError, match="not observable"):
            m.augmented_model(force_order, accelerometer, gravity)  # type: ignore[arg-type]
        aug = m.augmented_model(
            force_order, accelerometer, gravity, allow_unobservable=True  # type: ignore[arg-type]
        )
        assert _observability_rank(aug) < len(aug.state)
        return
    aug = m.augmented_model(force_order, accelerometer, gravity)  # type: ignore[arg-type]
    n = len(aug.state)
    assert aug.A_e.shape == (n, n) and aug.C_e.shape == (2, n)
    assert aug.B_e.shape == (n, len(aug.inputs)) and aug.D_e.shape == (2, len(aug.inputs))
    assert _observability_rank(aug) == n


def test_load_accelerometer_sees_no_gravity_directly() -> None:
    # a_l = xddot_l + a_g and xddot_l contains -a_g: the feedthrough of a_g cancels.
    aug = m.augmented_model(0, "load", "input")
    assert aug.D_e[:, 1] == sp.Matrix([0, 0])
    delta = m.augmented_model(0, "delta", "input")
    assert delta.D_e[:, 1] == sp.Matrix([0, -1])


def test_first_order_force_model_integrates_fdot() -> None:
    aug = m.augmented_model(1, "delta", "none")
    i_f, i_fd = aug.state.index("f_ext"), aug.state.index("fdot_ext")
    assert aug.A_e[i_f, i_fd] == 1
    assert aug.B_w[i_fd, aug.process_noise.index("w_ext")] == 1


def test_gravity_state_is_a_random_walk() -> None:
    aug = m.augmented_model(0, "load", "state")
    i_g = aug.state.index("a_g")
    assert aug.A_e[i_g, :] == sp.zeros(1, len(aug.state))
    assert aug.B_w[i_g, aug.process_noise.index("w_g")] == 1
    # the gravity noise reaches the dynamics only through the a_g state
    assert aug.B_w[0, aug.process_noise.index("w_g")] == 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"force_order": 2}, "force_order"),
        ({"accelerometer": "gyro"}, "accelerometer"),
        ({"gravity": "maybe"}, "gravity"),
    ],
)
def test_bad_variant_is_rejected(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        m.augmented_model(**kwargs)  # type: ignore[arg-type]


# --------------------------------------------------------------------- mounted accelerometer
def test_a_mounted_accelerometer_reads_the_tangential_specific_force() -> None:
    """Issue 28: derived from the link point's position, the tangential axis reads
    r theta_l'' + g cos(theta_l - theta_g) and the radial one -r theta_l'^2 + g sin(...)
    (at theta_l = theta_g, the link horizontal, the sensor at rest reads +g tangentially)."""
    th = m.xl - m.theta_g
    assert sp.simplify(m.tangential_acceleration()
                       - (m.r_a * m.xl_dd + m.g_a * sp.cos(th))) == 0
    assert sp.simplify(m.radial_acceleration()
                       - (-m.r_a * m.xl_d**2 + m.g_a * sp.sin(th))) == 0
    at_rest = m.tangential_acceleration().subs({m.xl_dd: 0, m.xl: m.theta_g})
    assert at_rest == m.g_a


@pytest.mark.parametrize("order", [0, 1])
def test_the_mounted_row_is_the_reading_linearised(order: int) -> None:
    """C x + D u + c0 has the exact reading's value and slope in theta_l at theta_0 (and no
    second derivative); with g = 0 it is r times the load accelerometer's row."""
    C, D, c0 = m.tangential_row(order)  # type: ignore[arg-type]
    am = m.augmented_model(order, "load", "none", sensors=("load_accel",))  # type: ignore[arg-type]
    assert sp.simplify(C.subs(m.g_a, 0) - m.r_a * am.C_e) == sp.zeros(1, C.shape[1])
    assert c0.subs(m.g_a, 0) == 0 and D == sp.zeros(1, 1)
    state = [{"xdot_m": m.xm_d, "x_m": m.xm, "xdot_l": m.xl_d, "x_l": m.xl, "f_ext": m.f_ext,
              "fdot_ext": m.f_ext_d}[n] for n in am.state]
    linear = (C * sp.Matrix(state))[0] + c0
    exact = m.tangential_acceleration().subs(m.xl_dd, (am.C_e * sp.Matrix(state))[0])
    at = {m.xl: m.theta_0}
    assert sp.simplify((linear - exact).subs(at)) == 0
    assert sp.simplify((linear - exact).diff(m.xl).subs(at)) == 0
    assert sp.simplify((exact - linear).diff(m.xl, 2).subs(at)
                       + m.g_a * sp.cos(m.theta_0 - m.theta_g)) == 0


def test_nullspace_is_sympys_reduced_in_the_field_of_the_symbols() -> None:
    a, b = sp.symbols("a b", positive=True)
    hidden_zero = sp.expand((a + 1) ** 2) - a**2 - 2 * a - 1  # zero only once expanded
    mats = [
        sp.Matrix([[a, b, a + b], [2 * a, 2 * b, 2 * (a + b)], [0, 0, hidden_zero]]),
        sp.Matrix([[0, b, 1 / (a + b), 0], [0, a * b, a / (a + b), 1]]),
        sp.Matrix([[a, 1], [1, 1 / a]]),
        sp.eye(3),
    ]
    for mat in mats:
        got, want = m.nullspace(mat), mat.nullspace(simplify=True)
        assert len(got) == len(want) == mat.shape[1] - mat.rank(simplify=True)
        for v, w in zip(got, want, strict=True):
            assert sp.simplify(v - w) == sp.zeros(mat.shape[1], 1)
            assert mat * v == sp.zeros(mat.shape[0], 1) or sp.simplify(mat * v).is_zero_matrix


def test_unobservable_directions_are_sympys_nullspace_simplified() -> None:
    # the committed UNOBSERVABLE's printed basis was computed by Matrix.nullspace(simplify=True)
    for sensors in (("load_accel",), ("load_gyro",), ("motor_encoder",)):
        am = m.augmented_model(0, "load", "none", sensors=sensors)
        O = sp.Matrix.vstack(*(am.C_e * am.A_e**i for i in range(am.A_e.shape[0])))
        want = [sp.simplify(v) for v in O.nullspace(simplify=True)]
        assert [str(list(v)) for v in m.unobservable_directions(sensors)] == [
            str(list(v)) for v in want]


def test_unobservable_sets_are_each_sets_own_directions() -> None:
    # the shared observability matrix, its rows picked per set, and the skip of a set that
    # holds an observable one give each set's own unobservable_directions, in
    # combinations' order
    from itertools import combinations

    from sea_codegen.sensors import SENSOR_NAMES

    every = [c for r in range(1, len(SENSOR_NAMES) + 1)
             for c in combinations(SENSOR_NAMES, r)]
    sets = m.unobservable_sets()
    assert list(sets) == every
    for names in every:
        assert [str(list(v)) for v in sets[names]] == [
            str(list(v)) for v in m.unobservable_directions(names)], names
    assert any(sets.values()) and not all(sets.values())
    assert [str(list(v)) for v in m.unobservable_sets(("load_gyro",), 1)[("load_gyro",)]] == [
        str(list(v)) for v in m.unobservable_directions(("load_gyro",), 1)]


def test_unobservable_sets_reduce_no_set_that_holds_an_observable_one(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # the motor and the load encoder each see the whole state: of the 31 sets only the 5
    # singles and the 4 sets of the three others (the blind ones) are reduced
    calls = []
    reduce = m._nullspace_of

    def counted(mat: object) -> list[sp.Matrix]:
        calls.append(mat)
        return reduce(mat)  # type: ignore[arg-type]

    monkeypatch.setattr(m, "_nullspace_of", counted)
    sets = m.unobservable_sets()
    assert len(sets) == 31 and len(calls) == 5 + 4
