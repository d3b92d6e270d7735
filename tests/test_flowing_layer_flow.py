"""The closed-form FL action: limits, reference integrator, reversibility, volume."""

import math

import numpy as np
import pytest

from pwi_geom import Protocol, action_map, forward, half_map
import flowing_layer as fl

P5757 = Protocol(57, 57)
PROTOCOLS = [Protocol(57, 57), Protocol(45, 45), Protocol(90, 90), Protocol(30, 70),
             Protocol(40, 100, axis_angle=60), Protocol(75, 20, axis_angle=120, sense="right")]
IFACES = ["paper", "balanced", "conservative"]


def shell(n, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    x[:, 1] = -np.abs(x[:, 1])
    return x / np.linalg.norm(x, axis=1)[:, None]


def ball(n, seed=0):
    rng = np.random.default_rng(seed + 1000)
    return shell(n, seed) * rng.uniform(0, 1, size=(n, 1)) ** (1 / 3)


def canonical(p, action="U"):
    """World point -> (X, Y, Z) in the frame of the action."""
    act = P5757.actions[0 if action == "U" else 1]
    return np.stack([p @ act.downstream, p[:, 1], p @ act.axis], axis=1)


def world(c, action="U"):
    act = P5757.actions[0 if action == "U" else 1]
    return (c[:, :1] * act.downstream + c[:, 1:2] * np.array([0.0, 1.0, 0.0])
            + c[:, 2:3] * act.axis)


# -- eps = 0 is the PWI ---------------------------------------------------------
@pytest.mark.parametrize("prot", PROTOCOLS, ids=repr)
def test_eps0_is_pwi_float_map(prot):
    x = shell(3000, 1)
    assert np.abs(fl.fl_map(x, prot, 0.0, 4) - forward(x, prot, 4)).max() < 1e-11
    assert np.abs(fl.fl_half_map(x, prot, 0.0) - half_map(x, prot)).max() < 1e-12
    for k, name in enumerate("UW"):
        got = fl.flow(x, prot, name, 0.0, prot.actions[k].theta)
        assert np.abs(got - action_map(x, prot, name)).max() < 1e-12


def _cut_distance(prot, x):
    """Distance of x and U(x) to the cuts of U and W, and of the images to the rim."""
    U, W = prot.actions
    ux = half_map(x, prot)
    d = np.minimum(np.abs(x @ U.cut_normal), np.abs(ux @ W.cut_normal))
    return np.minimum(d, np.minimum(np.abs(ux[:, 1]), np.abs(forward(x, prot, 1)[:, 1])))


@pytest.mark.parametrize("prot", PROTOCOLS[:4], ids=repr)
def test_eps_to_zero_converges_linearly_to_pwi(prot):
    x = shell(4000, 2)
    x = x[_cut_distance(prot, x) > 0.05]
    ref = forward(x, prot, 1)
    errs = np.array([np.abs(fl.fl_map(x, prot, e, 1) - ref).max() for e in (1e-2, 1e-3, 1e-4)])
    assert errs[-1] < 1e-3
    assert np.all(errs < 2 * math.pi * np.array([1e-2, 1e-3, 1e-4]))
    ratios = errs[:-1] / errs[1:]
    assert np.all((ratios > 7) & (ratios < 13)), errs


def test_W_is_U_with_x_and_z_interchanged():
    x = ball(2000, 3)
    S = np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0]], float)
    for iface in IFACES:
        for t in (0.3, 1.7, 9.0):
            w = fl.flow(x, P5757, "W", 0.2, t, interface=iface)
            u = fl.flow(x @ S, P5757, "U", 0.2, t, interface=iface) @ S
            assert np.abs(w - u).max() < 1e-12


# -- the closed form is the flow of the stated velocity field -------------------
@pytest.mark.parametrize("iface", IFACES)
def test_time_derivative_is_the_velocity_field(iface):
    eps = 0.2
    x = ball(3000, 4)
    c = canonical(x)
    R0sq = 1 - c[:, 2] ** 2
    k = {"paper": eps, "balanced": eps / math.sqrt(1 + eps ** 2), "conservative": eps}[iface]
    kap = 1 - eps ** 2 if iface == "conservative" else 1.0
    delta = k * np.sqrt(np.clip(R0sq - c[:, 0] ** 2, 0, None))
    layer = c[:, 1] >= -delta
    assert np.array_equal(layer, fl.in_layer(x, P5757, "U", eps, interface=iface))
    # stay away from the interface, the free surface and the rim
    ok = (np.abs(c[:, 1] + delta) > 1e-3) & (c[:, 1] < -1e-3) & (delta > 1e-2) | ~layer & (np.abs(c[:, 1] + delta) > 1e-3)
    h = 1e-6
    vel = (canonical(fl.flow(x, P5757, "U", eps, h, interface=iface))
           - canonical(fl.flow(x, P5757, "U", eps, 0.0, interface=iface))) / h
    X, Y = c[:, 0], c[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        expect = np.where(layer[:, None],
                          # v = -kap Y (d delta / dX) / eps^2 (= kap X Y / delta for k = eps)
                          np.stack([kap * (delta + Y) / eps ** 2, kap * k ** 2 * X * Y / (eps ** 2 * delta)],
                                   axis=1),
                          np.stack([Y, -X], axis=1))
    rel = np.abs(vel[:, :2] - expect) / (1 + np.abs(expect))
    assert np.abs(vel[:, 2]).max() < 1e-9  # planar: Z is constant
    assert np.nanmax(rel[ok]) < 1e-4


# -- agreement with the paper's integrator as dt -> 0 ---------------------------
@pytest.mark.parametrize("iface", IFACES)
def test_reference_integrator_converges_to_closed_form(iface):
    eps = 0.15
    x = ball(300, 5)
    th = P5757.actions[0].theta
    exact = fl.flow(x, P5757, "U", eps, th, interface=iface)
    start = fl.in_layer(x, P5757, "U", eps, interface=iface)
    end = fl.in_layer(exact, P5757, "U", eps, interface=iface)
    crossing = start != end
    assert crossing.sum() > 30  # the sample does cross the interface
    dts = fl.PAPER_DT * np.array([16.0, 8.0, 4.0, 2.0])
    errs, errs_cross = [], []
    for dt in dts:
        ref = fl.reference_flow(x, P5757, "U", eps, th, dt=dt, interface=iface)
        e = np.linalg.norm(ref - exact, axis=1)
        errs.append(e.max())
        errs_cross.append(e[crossing].max())
    errs = np.array(errs)
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 0.8 < slope < 1.3, (errs, slope)  # first order (the interface crossings)
    assert np.all(np.diff(errs_cross) < 0)
    assert errs[-1] < 2e-3


def test_reference_integrator_converges_over_full_iterations():
    eps = 0.15
    x = ball(50, 6)
    exact = fl.fl_map(x, P5757, eps, 2)
    e1 = np.abs(fl.reference_map(x, P5757, eps, 2, dt=8 * fl.PAPER_DT) - exact).max()
    e2 = np.abs(fl.reference_map(x, P5757, eps, 2, dt=2 * fl.PAPER_DT) - exact).max()
    assert e2 < e1 / 2.5 and e2 < 0.01


# -- layer transit time ---------------------------------------------------------
def test_paper_layer_transit_time_is_eps_pi_by_the_integrator():
    """An independent check: integrate the field from the entry point for eps*pi."""
    eps = 0.15
    rng = np.random.default_rng(7)
    z = rng.uniform(-0.9, 0.9, 40)
    R0 = np.sqrt(1 - z ** 2)
    a = R0 * rng.uniform(0.05, 0.999, 40)
    dlt = eps * np.sqrt(R0 ** 2 - a ** 2)
    entry = world(np.stack([-a, -dlt, z], axis=1))
    target = world(np.stack([a, -dlt, z], axis=1))
    T = eps * math.pi
    ref = fl.reference_flow(entry, P5757, "U", eps, T, dt=T / 4000)
    assert np.abs(ref - target).max() < 2e-4
    # the closed form agrees to rounding, and is still in the layer just before
    assert np.abs(fl.flow(entry, P5757, "U", eps, T) - target).max() < 1e-12
    assert fl.in_layer(fl.flow(entry, P5757, "U", eps, 0.999 * T), P5757, "U", eps).all()
    for zz, aa in zip(z[:5], a[:5]):
        assert fl.layer_transit_time(aa, zz, eps) == pytest.approx(T, rel=1e-15)


def test_balanced_transit_time_matches_its_integrator():
    eps = 0.2
    c = eps / math.sqrt(1 + eps ** 2)
    for z, a in [(0.0, 0.5), (0.3, 0.9), (-0.6, 0.1), (0.1, 0.99)]:
        R0 = math.sqrt(1 - z * z)
        T = fl.layer_transit_time(a, z, eps, interface="balanced")
        # every transit takes eps pi sqrt(1 + eps^2)
        assert T == pytest.approx(eps * math.pi * math.sqrt(1 + eps ** 2), rel=1e-14)
        dlt = c * math.sqrt(R0 ** 2 - a ** 2)
        entry = world(np.array([[-a, -dlt, z]]))
        target = world(np.array([[a, -dlt, z]]))
        ref = fl.reference_flow(entry, P5757, "U", eps, T, dt=T / 4000, interface="balanced")
        assert np.abs(ref - target).max() < 5e-4
        assert np.abs(fl.flow(entry, P5757, "U", eps, T, interface="balanced") - target).max() < 1e-12


def _balanced_velocity(X, Y, R0sq, eps):
    """The flux-balanced layer, written out independently of the package:
    delta = eps s / sqrt(1 + eps^2), u = (delta + Y) / eps^2, v = -Y ddelta/dX / eps^2."""
    s = math.sqrt(max(R0sq - X * X, 0.0))
    delta = eps * s / math.sqrt(1 + eps * eps)
    if Y >= -delta and delta > 0:
        ddx = -eps * X / (s * math.sqrt(1 + eps * eps))
        return (delta + Y) / eps ** 2, -Y * ddx / eps ** 2
    return Y, -X


def test_balanced_layer_is_divergence_free_with_balanced_fluxes():
    eps, R0sq, h = 0.15, 0.8, 1e-5
    rng = np.random.default_rng(3)
    for X in rng.uniform(-0.85, 0.85, 20):
        s = math.sqrt(R0sq - X * X)
        delta = eps * s / math.sqrt(1 + eps ** 2)
        Y = -delta * rng.uniform(0.1, 0.9)
        div = ((_balanced_velocity(X + h, Y, R0sq, eps)[0] - _balanced_velocity(X - h, Y, R0sq, eps)[0])
               + (_balanced_velocity(X, Y + h, R0sq, eps)[1] - _balanced_velocity(X, Y - h, R0sq, eps)[1])) / (2 * h)
        assert abs(div) < 1e-6
        # the literal "x y / delta" with the thinner layer is not divergence-free
        lit = -X / (eps * s * math.sqrt(1 + eps ** 2)) + X * math.sqrt(1 + eps ** 2) / (eps * s)
        assert lit == pytest.approx(X * eps / (s * math.sqrt(1 + eps ** 2)), rel=1e-9)
    # flux through x = 0: layer (delta^2 / (2 eps^2)) equals bulk ((R0^2 - delta^2) / 2)
    d0 = eps * math.sqrt(R0sq) / math.sqrt(1 + eps ** 2)
    assert d0 ** 2 / (2 * eps ** 2) == pytest.approx((R0sq - d0 ** 2) / 2, rel=1e-14)


def test_balanced_closed_form_follows_the_independent_velocity_field():
    """Adaptive integration of the field above, with exact interface events."""
    from scipy.integrate import solve_ivp

    eps = 0.15
    U = P5757.actions[0]
    D, ax = U.downstream, U.axis
    x = ball(25, 31)
    T = 2.3
    got = fl.flow(x, P5757, "U", eps, T, interface="balanced")
    c = eps / math.sqrt(1 + eps ** 2)
    n_cross = 0
    for p, g in zip(x, got):
        X, Y, Z = p @ D, p[1], p @ ax
        R0sq = 1 - Z * Z

        def gap(t, y):
            return y[1] + c * math.sqrt(max(R0sq - y[0] ** 2, 0.0))

        t, y = 0.0, np.array([X, Y])
        lay = gap(0, y) >= 0
        while t < T:
            gap.terminal, gap.direction = True, (-1 if lay else 1)
            sol = solve_ivp(lambda t, y: _balanced_velocity(y[0], y[1] + (1e-14 if lay else -1e-14), R0sq, eps),
                            (t, T), y, method="DOP853", rtol=1e-12, atol=1e-12, events=gap)
            if sol.status == 1 and sol.t_events[0].size:
                t, y, lay = float(sol.t_events[0][0]), sol.y_events[0][0], not lay
                n_cross += 1
            else:
                t, y = T, sol.y[:, -1]
        want = y[0] * D + np.array([0.0, y[1], 0.0]) + Z * ax
        assert np.abs(want - g).max() < 1e-8
    assert n_cross >= 10


def test_balanced_is_conservative_with_the_thinner_layer():
    eps = 0.15
    e = eps / math.sqrt(1 + eps ** 2)
    x = ball(3000, 32)
    a = fl.fl_map(x, P5757, eps, 4, interface="balanced")
    b = fl.fl_map(x, P5757, e, 4, interface="conservative")
    assert np.abs(a - b).max() < 1e-12
    assert not np.allclose(a, fl.fl_map(x, P5757, eps, 4, interface="conservative"), atol=1e-3)


# -- domain, reversibility, group property -----------------------------------------
@pytest.mark.parametrize("iface", IFACES)
@pytest.mark.parametrize("eps", [0.05, 0.15, 0.45])
def test_particles_never_leave_the_domain(iface, eps):
    x = np.concatenate([ball(2000, 8), shell(500, 9)])
    n = 40
    for prot in (P5757, PROTOCOLS[4]):
        y = fl.fl_map(x, prot, eps, n, interface=iface)
        assert np.all(np.linalg.norm(y, axis=1) <= 1 + 1e-12)
        assert np.all(y[:, 1] <= 0.0)


@pytest.mark.parametrize("iface", IFACES)
def test_inverse_after_forward_returns_the_start(iface):
    x = ball(2000, 10)
    for prot in PROTOCOLS[:5]:
        # chaos amplifies rounding: 6 iterations keep it below 1e-10
        y = fl.fl_map(x, prot, 0.15, 6, interface=iface)
        assert np.abs(fl.fl_inverse(y, prot, 0.15, 6, interface=iface) - x).max() < 1e-10
        assert np.abs(fl.fl_map(fl.fl_inverse(x, prot, 0.15, 3, interface=iface), prot, 0.15, 3,
                                interface=iface) - x).max() < 1e-10


@pytest.mark.parametrize("iface", IFACES)
def test_flow_is_a_one_parameter_group(iface):
    x = ball(2000, 11)
    for t1, t2 in [(0.2, 0.9), (1.5, 4.0), (0.01, 30.0)]:
        a = fl.flow(fl.flow(x, P5757, "U", 0.15, t1, interface=iface), P5757, "U", 0.15, t2, interface=iface)
        b = fl.flow(x, P5757, "U", 0.15, t1 + t2, interface=iface)
        assert np.abs(a - b).max() < 1e-9
    y = fl.flow(x, P5757, "U", 0.15, 0.0, interface=iface)
    assert np.abs(y - x).max() < 1e-14


def test_bulk_to_bulk_preserves_radius():
    x = ball(3000, 12)
    eps = 0.15
    th = P5757.actions[0].theta
    y = fl.flow(x, P5757, "U", eps, th)
    bb = ~fl.in_layer(x, P5757, "U", eps) & ~fl.in_layer(y, P5757, "U", eps)
    assert bb.sum() > 1000
    assert np.abs(np.linalg.norm(y[bb], axis=1) - np.linalg.norm(x[bb], axis=1)).max() < 1e-13


# -- Jacobian determinants --------------------------------------------------------
def _det_by_region(iface, eps=0.15, th=None):
    x = ball(3000, 13)
    x = x[(np.linalg.norm(x, axis=1) < 1 - 1e-5) & (x[:, 1] < -1e-5)]  # stencil inside the domain
    th = P5757.actions[0].theta if th is None else th
    h = 1e-7
    y = fl.flow(x, P5757, "U", eps, th, interface=iface)
    l0 = fl.in_layer(x, P5757, "U", eps, interface=iface)
    l1 = fl.in_layer(y, P5757, "U", eps, interface=iface)
    # drop points whose stencil straddles the interface at the start or the end
    st = np.concatenate([x + h * s * e for e in np.eye(3) for s in (1, -1)])
    same = np.all((fl.in_layer(st, P5757, "U", eps, interface=iface).reshape(6, -1) == l0), axis=0)
    ys = fl.flow(st, P5757, "U", eps, th, interface=iface)
    same &= np.all((fl.in_layer(ys, P5757, "U", eps, interface=iface).reshape(6, -1) == l1), axis=0)
    d = fl.jacobian_det(x, P5757, eps, action="U", duration=th, interface=iface, h=h)
    return d[same], l0[same], l1[same]


def test_paper_jacobian_takes_exactly_three_values():
    eps = 0.15
    d, l0, l1 = _det_by_region("paper", eps)
    bl, lb, same = ~l0 & l1, l0 & ~l1, l0 == l1
    assert bl.sum() > 100 and lb.sum() > 100 and same.sum() > 1000
    tol = 1e-6
    assert np.abs(d[same] - 1).max() < tol
    # bulk -> layer expands by 1/(1 - eps^2), layer -> bulk contracts by (1 - eps^2)
    assert np.abs(d[bl] - 1 / (1 - eps ** 2)).max() < tol
    assert np.abs(d[lb] - (1 - eps ** 2)).max() < tol


def test_conservative_jacobian_is_one_everywhere():
    d, l0, l1 = _det_by_region("conservative")
    assert (l0 != l1).sum() > 200
    assert np.abs(d - 1).max() < 1e-6


def test_balanced_jacobian_is_one_everywhere():
    d, l0, l1 = _det_by_region("balanced")
    assert (l0 != l1).sum() > 200
    assert np.abs(d - 1).max() < 1e-6
    # a short action keeps many particles in the layer (layer -> layer)
    d, l0, l1 = _det_by_region("balanced", th=0.2)
    assert (l0 & l1).sum() > 100 and (l0 != l1).sum() > 100
    assert np.abs(d - 1).max() < 1e-6


# -- input validation --------------------------------------------------------------
@pytest.mark.parametrize("eps", [0.5, -0.01, float("nan"), 1.0, float("inf")])
def test_bad_eps(eps):
    with pytest.raises(ValueError, match=r"eps .*\[0, 0.5\)"):
        fl.fl_map([0.0, -0.5, 0.0], P5757, eps)


@pytest.mark.parametrize("pts, match", [
    ([0.0, 0.5, 0.0], "lower half ball"),
    ([0.9, -0.9, 0.0], "lower half ball"),
    ([float("nan"), -0.5, 0.0], "NaN"),
    ([[0.0, -0.5]], "shape"),
    (np.zeros((2, 3, 1)), "shape"),
])
def test_bad_points(pts, match):
    for fn in (lambda p: fl.fl_map(p, P5757, 0.1), lambda p: fl.flow(p, P5757, "U", 0.1, 1.0),
               lambda p: fl.in_layer(p, P5757, "W", 0.1), lambda p: fl.fl_inverse(p, P5757, 0.1)):
        with pytest.raises(ValueError, match=match):
            fn(pts)


def test_bad_other_arguments():
    x = [0.0, -0.5, 0.0]
    with pytest.raises(ValueError, match="action"):
        fl.flow(x, P5757, "V", 0.1, 1.0)
    with pytest.raises(ValueError, match="duration"):
        fl.flow(x, P5757, "U", 0.1, -1.0)
    with pytest.raises(ValueError, match="interface"):
        fl.fl_map(x, P5757, 0.1, interface="exact")
    with pytest.raises(ValueError, match="iterations "):
        fl.fl_map(x, P5757, 0.1, -1)
    with pytest.raises(TypeError, match="Protocol"):
        fl.fl_map(x, (57, 57), 0.1)
    with pytest.raises(TypeError, match="eps"):
        fl.fl_map(x, P5757, "0.1")
    assert fl.fl_map(x, P5757, 0.1).shape == (3,)


def test_fast_paths_agree_with_the_general_phase_shift():
    """The kernel's shortcuts (pure rotation, one transit, one crossing) against the
    general streamline-phase formula, point by point."""
    from flowing_layer import _kernels as K

    rng = np.random.default_rng(14)
    c = canonical(ball(3000, 14))
    for eps, kap, iface in [(0.15, 1.0, "paper"), (0.3, 1 - 0.3 ** 2, "conservative"), (0.02, 1.0, "paper")]:
        for t in (0.05, 0.7, 1.4, 3.0):
            got = canonical(fl.flow(world(c), P5757, "U", eps, t, interface=iface))
            ref = np.array([K._paper_phase_shift(X, Y, 1 - Z * Z, eps, t, kap) for X, Y, Z in c])
            assert np.abs(got[:, :2] - ref).max() < 1e-12, (eps, t, iface)


@pytest.mark.parametrize("bad, match", [(float("nan"), "NaN"), (float("inf"), "NaN"), (0.5, "lower half ball"),
                                        (-1.2, "lower half ball")])
def test_bad_points_in_large_arrays(bad, match):
    x = np.zeros((10_000, 3))
    x[:, 1] = -0.5
    x[7777, 1] = bad
    with pytest.raises(ValueError) as exc:
        fl.fl_map(x, P5757, 0.1)
    assert match in str(exc.value) and "point 7777" in str(exc.value)
    x[7777, 1] = -0.5
    assert fl.fl_map(x, P5757, 0.1).shape == (10_000, 3)


def test_free_surface_at_the_rim_stays_in_the_domain():
    """A layer particle on the free surface near the rim, whose layer phase reaches about pi
    at the end of the step: rounding once made Y blow up (|p| = 1.56); the exact answer is Y ~ 0."""
    y = fl.flow([-0.072, 0.0, 0.3], P5757, "U", 0.15, 0.2469517020871717)
    assert -1e-9 <= y[1] <= 0.0 and np.linalg.norm(y) <= 1 + 1e-12
    rng = np.random.default_rng(40)
    for eps in (0.15, 0.45):
        for iface in IFACES:
            z = rng.uniform(-0.95, 0.95, 4000)
            r0 = np.sqrt(1 - z * z)
            x = r0 * np.sign(rng.uniform(-1, 1, 4000)) * (1 - 10.0 ** rng.uniform(-16, -2, 4000))
            pts = world(np.stack([x, np.zeros_like(x), z], axis=1))
            e = fl.layer_thickness(pts, eps, interface=iface)
            for t in (1e-9, 0.2469517020871717, 1.0):
                for p0 in (pts, pts * (1 - 1e-12)):
                    y = fl.flow(p0, P5757, "U", eps, t, interface=iface)
                    assert np.linalg.norm(y, axis=1).max() <= 1 + 1e-12 and y[:, 1].max() <= 0.0
                    if t < 1e-6:  # a tiny step: nobody moves far
                        assert np.abs(y - p0).max() < 1e-6
            assert e.max() <= eps
    # on the free surface (y = 0 exactly) the layer streamline is the surface: Y stays ~0
    # (sa2 = R0^2 - a^2 is computed without cancellation)
    xs = world(np.stack([np.linspace(-0.9, 0.9, 200), np.zeros(200), np.full(200, 0.2)], axis=1))
    y = fl.flow(xs, P5757, "U", 0.15, 0.05)
    inl = fl.in_layer(y, P5757, "U", 0.15)
    assert np.abs(y[inl, 1]).max() < 1e-15
