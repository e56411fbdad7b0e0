"""Tests of ``nh_envs.references`` (docs/models.md "References")."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nh_envs.references import (
    REFERENCES,
    Circle,
    FigureEight,
    Lemniscate,
    Line,
    Path,
    RandomSpline,
    RefSample,
    Sine,
    TargetPose,
    VerticalLine,
    bspline_basis_matrix,
    check_feasible,
    make_path,
    make_reference,
)

FIELDS = ("x", "y", "theta", "v", "omega", "dv", "domega", "ddomega")

CASES = {
    "circle": Circle(radius=1.5, speed=0.7, centre=(0.3, -1.0), phase=0.4),
    "circle_cw": Circle(radius=2.0, speed=0.5, ccw=False),
    "circle_rev": Circle(radius=1.0, speed=0.4, reverse=True),
    "line": Line(start=(1.0, 2.0), heading=math.atan(-0.5), speed=0.5),
    "line_back": Line(heading=3.0, speed=0.3),
    "vertical_line": VerticalLine(),
    "lemniscate": Lemniscate(scale=2.0, period=20.0),
    "lemniscate_rev": Lemniscate(scale=1.0, period=15.0, reverse=True),
    "figure_eight": FigureEight(scale=1.5, period=25.0, aspect=1.3),
    "sine": Sine(amplitude=0.8, wavelength=3.0, speed=0.6, heading=2.5),
    "random_spline": RandomSpline(seed=3),
    "random_spline_rev": RandomSpline(seed=11, reverse=True),
}
TIMES = (0.0, 0.37, 3.1, 7.7, 13.9, 29.5, 61.3)


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


# ----------------------------------------------------------------------------- derivatives
@pytest.mark.parametrize("key", sorted(CASES))
def test_analytic_derivatives_match_finite_differences(key: str) -> None:
    """θ, v, ω, v̇, ω̇, ω̈ against central differences (h = 1e-4 s; error O(h²) ≲ 1e-7).

    Tolerance 1e-6 absolute + 1e-6 relative, except ω̈ (2e-5): the spline's 5th derivative
    jumps at knots (t = 0 is one), so a difference across a knot is only O(h) accurate.
    """
    ref = CASES[key]
    h = 1e-4
    for t in TIMES:
        s, sp, sm = ref.sample(t), ref.sample(t + h), ref.sample(t - h)
        xp, yp = ref.position(t + h)
        xm, ym = ref.position(t - h)
        vx, vy = (xp - xm) / (2 * h), (yp - ym) / (2 * h)
        # the unicycle kinematics: ṗ = v (cos θ, sin θ)
        assert vx == pytest.approx(s.v * math.cos(s.theta), abs=1e-6, rel=1e-6)
        assert vy == pytest.approx(s.v * math.sin(s.theta), abs=1e-6, rel=1e-6)
        assert (s.x, s.y) == pytest.approx(ref.position(t), abs=1e-12)
        for name, der in (
            ("theta", "omega"),
            ("v", "dv"),
            ("omega", "domega"),
            ("domega", "ddomega"),
        ):
            fd = (getattr(sp, name) - getattr(sm, name)) / (2 * h)
            tol = 2e-5 if der == "ddomega" else 1e-6
            assert fd == pytest.approx(getattr(s, der), abs=tol, rel=1e-6), (key, t, der)


@pytest.mark.parametrize("key", sorted(CASES))
def test_scalar_sample_equals_array_sample(key: str) -> None:
    ref = CASES[key]
    t = np.array(TIMES + (-2.5, 100.0))
    arr = ref.sample(t, np)
    xa, ya = ref.position(t, np)
    for i, ti in enumerate(t):
        sc = ref.sample(float(ti))
        for f in FIELDS:
            a = np.asarray(getattr(arr, f))
            assert a.shape == t.shape, f
            assert getattr(sc, f) == pytest.approx(float(a[i]), abs=1e-11, rel=1e-11), f
        assert ref.position(float(ti)) == pytest.approx((xa[i], ya[i]), abs=1e-11)


@pytest.mark.parametrize("key", sorted(CASES))
def test_theta_is_continuous(key: str) -> None:
    ref = CASES[key]
    horizon = 2.2 * (ref.period or 30.0)
    t = np.linspace(-3.0, horizon, 20001)
    s = ref.sample(t, np)
    dth = np.diff(s.theta)
    assert np.max(np.abs(dth)) < 0.05
    assert np.all(np.abs(s.v) > 0)


@given(t=st.floats(-100.0, 100.0, allow_nan=False))
@settings(max_examples=60, deadline=None)
def test_theta_is_tangent_for_any_time(t: float) -> None:
    for ref in CASES.values():
        s = ref.sample(t)
        h = 1e-5
        xp, yp = ref.position(t + h)
        xm, ym = ref.position(t - h)
        tangent = math.atan2(yp - ym, xp - xm)
        expected = tangent + (math.pi if s.v < 0 else 0.0)
        assert abs(_wrap(s.theta - expected)) < 1e-5


# ----------------------------------------------------------------------------- closed forms
def test_circle_closed_form() -> None:
    c = Circle(radius=2.0, speed=2.0)  # Dong & Xu (2001), §IV: v_r = 2, ω_r = 1
    s = c.sample(0.0)
    assert (s.x, s.y, s.theta) == pytest.approx((2.0, 0.0, math.pi / 2))
    assert (s.v, s.omega, s.dv, s.domega, s.ddomega) == pytest.approx((2, 1, 0, 0, 0), abs=1e-12)
    for t in (0.5, 3.0, 10.0):
        s = c.sample(t)
        assert (s.x, s.y) == pytest.approx((2 * math.cos(t), 2 * math.sin(t)))
        assert s.theta == pytest.approx(t + math.pi / 2)  # continuous, never wrapped
    cw = Circle(radius=0.5, speed=0.25, ccw=False, centre=(1, 1), phase=math.pi)
    s = cw.sample(0.0)
    assert (s.x, s.y) == pytest.approx((0.5, 1.0))
    assert s.omega == pytest.approx(-0.5)
    assert s.theta == pytest.approx(math.pi / 2)  # moving up at the leftmost point, cw
    assert c.period == pytest.approx(2 * math.pi)
    rev = Circle(radius=1.0, speed=0.5, reverse=True).sample(0.0)
    assert rev.v == pytest.approx(-0.5) and rev.omega == pytest.approx(0.5)
    assert rev.theta == pytest.approx(1.5 * math.pi)


def test_vertical_line_closed_form() -> None:
    """Fierro & Lewis (1997), §5.1: x = 1, y = v_r t, θ_r = 90°."""
    ref = VerticalLine(x0=1.0, speed=0.5)
    for t in (0.0, 1.0, 7.5):
        s = ref.sample(t)
        assert (s.x, s.y, s.theta, s.v) == pytest.approx((1.0, 0.5 * t, math.pi / 2, 0.5))
        assert (s.omega, s.dv, s.domega, s.ddomega) == (0.0, 0.0, 0.0, 0.0)


def test_line_keeps_heading_unwrapped() -> None:
    s = Line(heading=4.0).sample(2.0)
    assert s.theta == pytest.approx(4.0)


def test_target_pose() -> None:
    tp = TargetPose(1.0, -2.0, 0.3)
    s = tp.sample(5.0)
    assert (s.x, s.y, s.theta) == (1.0, -2.0, 0.3)
    assert (s.v, s.omega, s.dv, s.domega, s.ddomega) == (0.0,) * 5
    a = tp.sample(np.zeros(4), np)
    assert a.x.shape == (4,)
    assert make_reference(tp) is tp
    assert tp.feasibility("pioneer_p3dx").feasible
    with pytest.raises(ValueError, match="TargetPose.theta"):
        TargetPose(theta=float("nan"))


def test_lemniscate_and_figure_eight_differ_and_close() -> None:
    lem, f8 = Lemniscate(scale=1.0, period=10.0), FigureEight(scale=1.0, period=10.0)
    assert lem.position(0.0) == pytest.approx((0.0, 0.0))
    assert f8.position(0.0) == pytest.approx((1.0, 0.0))
    t = np.linspace(0, 10, 1001)
    ly = np.max(np.abs(lem.position(t, np)[1]))
    fy = np.max(np.abs(f8.position(t, np)[1]))
    assert ly == pytest.approx(0.5, rel=1e-3)
    assert fy == pytest.approx(math.sqrt(2) / 4, rel=1e-3)  # Bernoulli: a/(2√2)
    for ref in (lem, f8):
        s0, s1 = ref.sample(0.0), ref.sample(10.0)
        for f in FIELDS:
            assert getattr(s0, f) == pytest.approx(getattr(s1, f), abs=1e-9)


# ----------------------------------------------------------------------------- random spline
def test_bspline_basis_matrix() -> None:
    m = bspline_basis_matrix(5)
    assert m.shape == (6, 6)
    assert m[0] * 120 == pytest.approx([1, 26, 66, 26, 1, 0])
    assert m.sum(axis=1) == pytest.approx([1, 0, 0, 0, 0, 0])  # partition of unity


def test_random_spline_seeded() -> None:
    a, b, c = RandomSpline(seed=5), RandomSpline(seed=5), RandomSpline(seed=6)
    t = np.linspace(0, 50, 101)
    assert np.array_equal(a.position(t, np)[0], b.position(t, np)[0])
    assert a == b
    assert not np.allclose(a.position(t, np)[0], c.position(t, np)[0])
    assert a != c


@pytest.mark.parametrize("seed", range(12))
def test_random_spline_bounds(seed: int) -> None:
    ref = RandomSpline(seed=seed, max_curvature=1.5, speed=0.4)
    t = np.linspace(0.0, ref.period, 40001)
    s = ref.sample(t, np)
    kappa = np.abs(s.omega / s.v)
    assert kappa.max() <= 1.5
    assert s.v.min() >= 0.3 * 0.4 and s.v.max() <= 2.0 * 0.4
    mean_speed = np.trapezoid(s.v, t) / ref.period
    assert mean_speed == pytest.approx(0.4, rel=1e-4)


def test_random_spline_c3_across_knots() -> None:
    """Position and its first four derivatives continuous across every knot (C⁴ ⊃ C³)."""
    ref = RandomSpline(seed=2)
    n, period = ref.n_points, ref.period
    eps = 1e-9
    for k in range(n + 1):
        tk = k * period / n
        lo = ref._flat_raw(tk - eps * period, math)[:10]
        hi = ref._flat_raw(tk + eps * period, math)[:10]
        for a, b in zip(lo, hi):
            assert a == pytest.approx(b, abs=1e-6)


# ----------------------------------------------------------------------------- paths
def test_circle_path() -> None:
    R = 2.0
    path = make_path("circle", radius=R, speed=0.7, centre=[1.0, -1.0])
    assert path.closed
    assert path.length == pytest.approx(2 * math.pi * R, rel=1e-10)
    for s in (0.0, 1.0, 5.0, 12.0, 20.0):
        ps = path.sample_s(s)
        assert ps.kappa == pytest.approx(1.0 / R)
        assert ps.dkappa_ds == pytest.approx(0.0, abs=1e-10)
        assert (ps.x, ps.y) == pytest.approx((1 + R * math.cos(s / R), -1 + R * math.sin(s / R)))
    cw = make_path(Circle(radius=R, ccw=False))
    assert cw.sample_s(1.0).kappa == pytest.approx(-1.0 / R)


@pytest.mark.parametrize("guess", [None, "near"])
def test_circle_projection_signed_distance(guess: str | None) -> None:
    R = 2.0
    path = Path(Circle(radius=R))
    for ang in (0.3, 1.7, 3.0, 5.5):
        for r, d_exp in ((1.5, 0.5), (2.6, -0.6)):  # inside a ccw circle is LEFT
            x, y = r * math.cos(ang), r * math.sin(ang)
            g = None if guess is None else R * ang + 0.2
            pr = path.project(x, y, g)
            assert pr.d == pytest.approx(d_exp, abs=1e-9)
            assert (pr.s % path.length) == pytest.approx(R * ang, abs=1e-8)
            assert pr.theta % (2 * math.pi) == pytest.approx((ang + math.pi / 2) % (2 * math.pi))


def test_line_projection_and_array_path() -> None:
    path = make_path("line", start=[1.0, 2.0], heading=0.5, speed=0.5, t_end=40.0)
    assert not path.closed
    assert path.length == pytest.approx(20.0)
    ux, uy, nx, ny = math.cos(0.5), math.sin(0.5), -math.sin(0.5), math.cos(0.5)
    x, y = 1 + 3 * ux + 0.7 * nx, 2 + 3 * uy + 0.7 * ny
    pr = path.project(x, y)
    assert (pr.s, pr.d) == pytest.approx((3.0, 0.7), abs=1e-9)
    xs = np.array([x, 1 + 5 * ux - 0.2 * nx])
    ys = np.array([y, 2 + 5 * uy - 0.2 * ny])
    pa = path.project(xs, ys, m=np)
    assert pa.s == pytest.approx([3.0, 5.0], abs=1e-9)
    assert pa.d == pytest.approx([0.7, -0.2], abs=1e-9)


@pytest.mark.parametrize("name", ["lemniscate", "figure_eight", "sine", "random_spline"])
def test_path_geometry_by_finite_differences(name: str) -> None:
    path = make_path(name)
    h = 1e-4
    s_arr = np.linspace(0.1, path.length - 0.1, 7)
    arr = path.sample_s(s_arr, np)
    for i, s in enumerate(s_arr):
        p, pp, pm = path.sample_s(float(s)), path.sample_s(s + h), path.sample_s(s - h)
        # unit speed in s (arclength), tangent angle, curvature, dκ/ds
        assert (pp.x - pm.x) / (2 * h) == pytest.approx(math.cos(p.theta), abs=1e-6)
        assert (pp.y - pm.y) / (2 * h) == pytest.approx(math.sin(p.theta), abs=1e-6)
        assert (pp.theta - pm.theta) / (2 * h) == pytest.approx(p.kappa, abs=1e-6)
        assert (pp.kappa - pm.kappa) / (2 * h) == pytest.approx(p.dkappa_ds, abs=1e-5)
        assert float(arr.kappa[i]) == pytest.approx(p.kappa, abs=1e-10)
        # projection of an offset point recovers s and d, with and without a guess
        d = 0.05
        qx, qy = p.x - d * math.sin(p.theta), p.y + d * math.cos(p.theta)
        pr = path.project(qx, qy, float(s) + 0.03)
        assert pr.s == pytest.approx(s, abs=1e-7)
        assert pr.d == pytest.approx(d, abs=1e-8)
        # global search: the closest point (near a crossing it may lie on the other branch)
        pr = path.project(qx, qy)
        assert abs(pr.d) <= d + 1e-9
        assert math.hypot(qx - pr.x, qy - pr.y) == pytest.approx(abs(pr.d), abs=1e-9)


def test_path_reverse_follows_travel_direction() -> None:
    fwd, rev = make_path("lemniscate"), make_path("lemniscate", reverse=True)
    a, b = fwd.sample_s(1.3), rev.sample_s(1.3)
    assert (a.x, a.y, a.kappa) == pytest.approx((b.x, b.y, b.kappa))
    assert a.theta == pytest.approx(b.theta)


# ----------------------------------------------------------------------------- feasibility
def test_feasibility() -> None:
    slow = Circle(radius=1.0, speed=0.3)
    res = check_feasible(slow, "pioneer_p3dx")
    assert res.feasible and res.max_speed == pytest.approx(0.3)
    assert res.max_yaw_rate == pytest.approx(0.3)
    assert res.torque_limit == 3.0
    fast = Circle(radius=0.1, speed=10.0)
    # fierro_lewis has a centre-of-mass offset: m a ω² needs 250 N m > 150 N m
    with pytest.warns(UserWarning, match="infeasible"):
        res = check_feasible(fast, "fierro_lewis")
    assert not res.feasible and res.max_torque > res.torque_limit
    # p3dx (a = 0, no friction) needs no torque on a circle: speed limits reject it
    with pytest.warns(UserWarning, match="infeasible"):
        res = check_feasible(fast, "pioneer_p3dx", max_speed=1.2)
    assert not res.feasible
    # a fast lemniscate needs accelerations beyond the P3-DX's torque
    with pytest.warns(UserWarning):
        res = check_feasible(Lemniscate(scale=0.5, period=2.0), "pioneer_p3dx")
    assert not res.feasible and "torque" in res.message
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_feasible(Lemniscate(scale=1.0, period=30.0), "pioneer_p3dx").feasible


# ----------------------------------------------------------------------------- registry
def test_make_reference_registry() -> None:
    assert set(REFERENCES) == {
        "circle",
        "line",
        "lemniscate",
        "figure_eight",
        "sine",
        "random_spline",
        "vertical_line",
    }
    for name, cls in REFERENCES.items():
        ref = make_reference(name)
        assert isinstance(ref, cls) and ref.name == name
        assert make_reference(name, **ref.params()) == ref  # JSON-able round trip
        assert isinstance(cls.random(7), cls)
        assert cls.random(7) == cls.random(7)
    c = make_reference("circle", centre=[1, 2], radius=3)
    assert c == Circle(radius=3.0, centre=(1.0, 2.0))
    assert make_reference(c) is c


def test_make_reference_errors() -> None:
    with pytest.raises(ValueError, match="unknown reference 'spiral'.*circle"):
        make_reference("spiral")
    with pytest.raises(TypeError, match="radiuss.*valid.*radius"):
        make_reference("circle", radiuss=2.0)
    with pytest.raises(ValueError, match="Circle.radius"):
        make_reference("circle", radius=-1.0)
    with pytest.raises(ValueError, match="Lemniscate.period"):
        make_reference("lemniscate", period=0)
    with pytest.raises(ValueError, match="Line.start"):
        make_reference("line", start=[1.0])
    with pytest.raises(ValueError, match="RandomSpline.seed"):
        RandomSpline(seed=-1)
    with pytest.raises(ValueError, match="RandomSpline.n_points"):
        RandomSpline(n_points=3)
    with pytest.raises(ValueError, match="Sine.speed"):
        Sine(speed=float("inf"))
    with pytest.raises(TypeError):
        make_reference(Circle(), radius=2.0)


def test_invalid_values_name_the_field() -> None:
    with pytest.raises(TypeError, match="Circle.ccw"):
        Circle(ccw=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"Circle.centre\[1\]"):
        Circle(centre=(0.0, "a"))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="Sine.amplitude"):
        Sine(amplitude=-0.1)
    with pytest.raises(ValueError, match="TargetPose.x"):
        TargetPose(x=float("nan"))
    with pytest.raises(ValueError, match="Path.samples"):
        Path(Circle(), samples=8)
    with pytest.raises(ValueError, match="Path.t_end"):
        Path(Line(), t_end=0.0)
    with pytest.raises(ValueError, match="feasibility.dt"):
        Circle().feasibility("pioneer_p3dx", dt=0.0)


def test_refsample_is_frozen() -> None:
    s = RefSample(0, 0, 0, 1, 0, 0, 0, 0)
    with pytest.raises(AttributeError):
        s.x = 1.0  # type: ignore[misc]
    assert not hasattr(s, "__dict__")
