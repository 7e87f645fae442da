"""Prop. 2 functions, their dilation, the shipped coefficients and the certificate."""

import numpy as np
import pytest
import sympy as sp

import transverse as tv
from transverse.functions.chain import ChainTransverseFunction, stored_coefficients
from transverse.functions.search import certified_records, coefficient_digest

SEED = 12345


def prop2_symbolic(mu):
    """Prop. 2 written out with sympy from docs/mathematics.md section 2, independently of
    the code."""
    n = len(mu) + 2
    a = sp.symbols(f"a3:{n + 1}")
    f = [mu[0] * sp.sin(a[0]), mu[0] * sp.cos(a[0]), mu[0] ** 2 * sp.sin(2 * a[0]) / 4]
    for l in range(4, n + 1):
        m, al = mu[l - 3], a[l - 3]
        f1 = f[0]
        f = list(f)
        f[0] = f[0] + m * sp.sin(al)
        f[l - 2] = f[l - 2] + m ** (l - 2) * sp.cos(al)
        f.append(m ** (l - 1) * sp.sin(2 * al) / 4 + m ** (l - 2) * sp.cos(al) * f1)
    return sp.Matrix(f), a


@pytest.mark.parametrize("mu", [(0.7,), (0.3, 1.4), (0.2, 0.5, 5.0), (0.1, 0.4, 1.2, -2.0)])
def test_value_and_jacobian_match_proposition_2(mu):
    expr, angles = prop2_symbolic(mu)
    reference = tv.SymbolicTransverseFunction(expr, angles)
    f = ChainTransverseFunction(mu, construction="paper")
    alpha = np.random.default_rng(SEED).uniform(-7, 7, (50, len(mu)))
    np.testing.assert_allclose(f.value(alpha), reference.value(alpha), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f.jacobian(alpha), reference.jacobian(alpha), rtol=1e-12,
                               atol=1e-12)


@pytest.mark.parametrize("mu", [0.3, 1.0, -2.5])
@pytest.mark.parametrize("eps", [1.0, 0.2])
def test_det_H_of_f3_is_eps2_mu2_over_2_everywhere(mu, eps):
    # det H = mu^2/2 (docs/mathematics.md section 2); the dilation multiplies it by eps^(1+1+2-1-1).
    f = ChainTransverseFunction([mu], eps)
    alpha = np.linspace(0, 2 * np.pi, 721)[:, None]
    H = tv.transversality_matrix(tv.ChainSystem(3), f, alpha)
    np.testing.assert_allclose(np.linalg.det(H), eps**2 * mu**2 / 2, rtol=1e-12)


def test_dilation_scales_component_k_by_eps_to_its_weight():
    f1 = tv.chain_transverse_function(6)
    f = tv.chain_transverse_function(6, eps=0.3)
    alpha = np.random.default_rng(SEED).uniform(0, 2 * np.pi, (20, 4))
    weights = np.array([1, 1, 2, 3, 4, 5])
    np.testing.assert_allclose(f.value(alpha), f1.value(alpha) * 0.3**weights, rtol=1e-13)


SHIPPED = [(n, c) for c in ("product", "exponential")
           for n in sorted(stored_coefficients(c))]
# Certifying takes 2-4 s a function for n = 5..8 and the same on every run: the suite
# re-certifies n <= 5 and, for every n, checks that the shipped coefficients are exactly
# those that were certified; benchmarks/bench_certify.py re-certifies all of them.
RECERTIFIED_UP_TO = 5


def test_every_certificate_record_is_of_a_shipped_entry():
    records = certified_records()
    assert set(records) == {"product", "exponential"}
    for construction, table in records.items():
        assert set(table) == set(stored_coefficients(construction))


@pytest.mark.parametrize(("n", "construction"), SHIPPED)
def test_shipped_coefficients_are_those_certified_and_of_unit_size(n, construction):
    """Each shipped entry hashes to the record of its certificate, so that coefficients
    edited without re-certification (scripts/certify_stored_coefficients.py) fail here, and
    the record is of a certificate that holds, with the figures stored in chain_mu.json.
    Certification itself is in the next test for n <= 5 and in benchmarks/bench_certify.py
    for every n."""
    f = tv.chain_transverse_function(n, construction=construction)
    assert f.construction == construction
    record = certified_records()[construction][n]
    assert coefficient_digest(f) == record["sha256"], \
        "coefficients changed without re-certification: scripts/certify_stored_coefficients.py"
    assert record["holds"]
    # The double-precision minimum was confirmed in 50 digits at its point.
    assert record["verified_min_singular_value"] == pytest.approx(
        record["scaled_min_singular_value"], rel=1e-2)
    assert record["min_singular_value"] == pytest.approx(
        stored_coefficients(construction)[n]["min_singular_value"], rel=0.05)
    # Unit size: random points never exceed 1 and the refined maximum reaches it.
    alpha = np.random.default_rng(SEED).uniform(0, 2 * np.pi, (20_000, n - 2))
    assert np.linalg.norm(f.value(alpha), axis=-1).max() <= 1 + 1e-9
    assert f.size == pytest.approx(1.0, abs=1e-6)
    # eps <= 1 bounds |f_eps| by eps.
    small = tv.chain_transverse_function(n, eps=0.25, construction=construction)
    assert np.linalg.norm(small.value(alpha), axis=-1).max() <= 0.25 + 1e-9


@pytest.mark.parametrize(("n", "construction"),
                         [(n, c) for n, c in SHIPPED if n <= RECERTIFIED_UP_TO])
def test_shipped_coefficients_are_certified_as_recorded(n, construction):
    """The shipped functions of n <= 5 re-certified (n = 6..8: benchmarks/bench_certify.py),
    with the figures of their record and of chain_mu.json."""
    f = tv.chain_transverse_function(n, construction=construction)
    cert = tv.certify(tv.ChainSystem(n), f)
    assert cert.holds, cert.message
    # The double-precision minimum is confirmed in 50 digits at its point.
    assert cert.verified_min_singular_value == pytest.approx(cert.scaled_min_singular_value,
                                                             rel=1e-2)
    assert cert.min_singular_value == pytest.approx(
        stored_coefficients(construction)[n]["min_singular_value"], rel=0.05)
    record = certified_records()[construction][n]
    assert cert.min_singular_value == pytest.approx(record["min_singular_value"], rel=0.05)
    assert cert.scaled_min_singular_value == pytest.approx(record["scaled_min_singular_value"],
                                                           rel=0.05)


@pytest.mark.parametrize(("n", "zero"), [(3, 0), (4, 1), (5, 1), (6, 3)])
def test_a_function_with_one_zero_mu_is_not_certified(n, zero):
    mu = list(stored_coefficients("product")[n]["mu"])
    mu[zero] = 0.0
    cert = tv.certify(tv.ChainSystem(n), ChainTransverseFunction(mu))
    assert not cert.holds
    assert cert.min_singular_value < 1e-12


def test_certificate_finds_the_minimum_between_grid_points():
    # n = 4, mu = (2, 5): the grid alone overestimates; refinement must not increase it, and
    # the refined value must be a true value of sigma_min at the reported angle.
    f = ChainTransverseFunction([2.0, 5.0])
    system = tv.ChainSystem(4)
    cert = tv.certify(system, f, points_per_axis=24)
    assert cert.min_singular_value <= cert.grid_min
    H = tv.transversality_matrix(system, f, cert.worst_alpha)
    assert np.linalg.svd(H, compute_uv=False)[-1] == pytest.approx(cert.min_singular_value)
    fine = tv.certify(system, f, points_per_axis=400, refine=1)
    assert cert.min_singular_value == pytest.approx(fine.min_singular_value, rel=1e-3)


def test_certify_accepts_a_user_function_with_an_extra_angle():
    a, b = sp.symbols("a b")
    mu = 0.8
    expr = [mu * sp.sin(a) + 0.3 * sp.sin(b), mu * sp.cos(a), mu**2 * sp.sin(2 * a) / 4]
    f = tv.SymbolicTransverseFunction(expr, [a, b])
    cert = tv.certify(tv.ChainSystem(3), f)
    assert cert.holds
    # H is 3 x 4; its first three columns alone are f^3's H, so sigma_min is at least theirs.
    f3 = ChainTransverseFunction([mu])
    assert cert.min_singular_value >= tv.certify(tv.ChainSystem(3), f3).min_singular_value - 1e-9


def test_the_50_digit_recheck_rejects_a_minimum_made_of_rounding():
    # f2 carries 1e15 (sin^2 + cos^2 - 1): zero exactly, ~0.1 of rounding in double, and
    # f2 enters H through g1(f). The double search then finds a minimum well above the
    # threshold, of a matrix that is not H.
    a = sp.Symbol("a")
    mu = 0.8
    noise = 10**15 * (sp.sin(a) ** 2 + sp.cos(a) ** 2 - 1)
    expr = [mu * sp.sin(a), mu * sp.cos(a) + noise, mu**2 * sp.sin(2 * a) / 4]
    noisy = tv.certify(tv.ChainSystem(3), tv.SymbolicTransverseFunction(expr, [a]))
    exact = tv.certify(tv.ChainSystem(3), ChainTransverseFunction([mu]))
    assert exact.holds
    assert noisy.scaled_min_singular_value > 1e3 * noisy.rtol * exact.max_singular_value
    assert not noisy.holds and "rounding noise" in noisy.message
    # Exactly, the noisy expression is f^3: the recheck at the worst point sees f^3's H there.
    H3 = tv.transversality_matrix(tv.ChainSystem(3), ChainTransverseFunction([mu]),
                                  noisy.scaled_worst_alpha)
    assert abs(noisy.verified_min_singular_value - noisy.scaled_min_singular_value) > \
        0.01 * noisy.verified_min_singular_value
    assert np.linalg.det(H3) == pytest.approx(mu**2 / 2, rel=1e-12)


def test_a_numerical_function_is_certified_without_the_recheck():
    f3 = ChainTransverseFunction([0.9])

    class Numerical(tv.TransverseFunction):
        n, n_angles = 3, 1

        def _evaluate(self, alpha):
            return f3.value_and_jacobian(alpha)

    cert = tv.certify(tv.ChainSystem(3), Numerical())
    assert cert.holds and cert.verified_min_singular_value is None
    assert cert.min_singular_value == pytest.approx(
        tv.certify(tv.ChainSystem(3), f3).min_singular_value, rel=1e-9)


def test_too_few_angles_cannot_be_transverse():
    a = sp.Symbol("a")
    f = tv.SymbolicTransverseFunction([sp.sin(a), sp.cos(a), 0, 0], [a])
    cert = tv.certify(tv.ChainSystem(4), f)
    assert not cert.holds
    assert "impossible" in cert.message


def group_product(x, y):
    """(x*y)_1 = x1 + y1, (x*y)_k = y_k + sum_{j<=k-2} x_{k-j} y1^j / j!  (1-based k)."""
    from math import factorial

    z = y.copy()
    z[..., 0] = x[..., 0] + y[..., 0]
    for k in range(1, x.shape[-1]):
        for j in range(k):
            z[..., k] += x[..., k - j] * y[..., 0] ** j / factorial(j)
    return z


def test_the_chain_fields_are_left_invariant_for_the_group_law():
    # d/dy (x*y) at y = 0 maps g_i(0) to g_i(x): the group whose product builds f.
    rng = np.random.default_rng(3)
    for n in (3, 5, 7):
        x = rng.normal(size=n)
        G = tv.ChainSystem(n).G(np.stack([np.zeros(n), x]))
        for i in range(2):
            h = 1e-6
            dz = (group_product(x, h * G[0, :, i]) - group_product(x, -h * G[0, :, i])) / (2 * h)
            np.testing.assert_allclose(dz, G[1, :, i], atol=1e-8)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 8])
def test_product_construction_is_the_group_product_of_circles(n):
    rng = np.random.default_rng(n)
    mu = rng.uniform(-1.5, 1.5, n - 2)
    alpha = rng.uniform(0, 2 * np.pi, (25, n - 2))
    f = ChainTransverseFunction(mu).value(alpha)
    product = None
    for l in range(3, n + 1):  # h_l: f^3's circle in (x1, x_{l-1}, x_l), product h_n*...*h_3
        m, a = mu[l - 3], alpha[:, l - 3]
        h = np.zeros((len(alpha), n))
        h[:, 0], h[:, l - 2], h[:, l - 1] = m * np.sin(a), m ** (l - 2) * np.cos(a), \
            m ** (l - 1) * np.sin(2 * a) / 4
        product = h if product is None else group_product(h, product)
    np.testing.assert_allclose(f, product, atol=1e-12)
    if n <= 4:  # Prop. 2's truncation drops nothing yet
        paper = ChainTransverseFunction(mu, construction="paper").value(alpha)
        np.testing.assert_allclose(f, paper, atol=1e-13)


@pytest.mark.parametrize("n", [3, 4, 5, 7])
def test_exponential_construction_is_the_product_of_exact_group_exponentials(n):
    """f = E_n * ... * E_3 with E_l = exp(mu_l sin(a_l) X1 + nu_l cos(a_l) e_{l-1}): from the
    identity, follow the left-invariant field A g1 + B e_{l-1} (g1 = (1, 0, x2, ..., x_{n-1}),
    e_m constant; see the test above) for unit time, factor after factor, with solve_ivp."""
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(10 + n)
    mu, nu = rng.uniform(-1.2, 1.2, n - 2), rng.uniform(-1.2, 1.2, n - 2)
    alpha = rng.uniform(0, 2 * np.pi, (8, n - 2))
    f = ChainTransverseFunction(mu, construction="exponential", nu=nu)
    x = np.zeros((len(alpha), n))
    for l in range(n, 2, -1):
        A = mu[l - 3] * np.sin(alpha[:, l - 3])
        B = nu[l - 3] * np.cos(alpha[:, l - 3])

        def field(_t, y, A=A, B=B, l=l):
            y = y.reshape(-1, n)
            g1 = np.concatenate([np.ones((len(y), 1)), np.zeros((len(y), 1)), y[:, 1:-1]], 1)
            dy = A[:, None] * g1
            dy[:, l - 2] += B
            return dy.ravel()

        x = solve_ivp(field, (0, 1), x.ravel(), rtol=1e-12, atol=1e-14).y[:, -1].reshape(-1, n)
    np.testing.assert_allclose(f.value(alpha), x, atol=1e-10)
    # Its Jacobian is the exact derivative of that value.
    h = 1e-6
    numeric = np.stack([(f.value(alpha + h * e) - f.value(alpha - h * e)) / (2 * h)
                        for e in np.eye(n - 2)], axis=-1)
    np.testing.assert_allclose(f.jacobian(alpha), numeric, atol=1e-8)
    # nu defaults to mu_l^(l-2), the product's circles exponentiated: equal to the product
    # up to the terms of order >= 2 in mu_l sin(a_l), i.e. exactly equal for n = 3.
    if n == 3:
        np.testing.assert_allclose(
            ChainTransverseFunction(mu, construction="exponential").value(alpha),
            ChainTransverseFunction(mu).value(alpha), atol=1e-15)


@pytest.mark.parametrize("n", [5, 6, 7])
def test_the_stored_exponential_functions_need_less_control_than_the_product(n):
    """The default for n >= 5: a smaller gain from (17)'s right-hand side to (u1, u2), which
    is what makes the trains' controls smaller, and a larger sigma_min. On the product's
    worst point, and on the exponential's own (from the certificate's search).

    The sigma_min compared are those of the certificate records, which are of exactly these
    coefficients (see test_shipped_coefficients_are_those_certified_and_of_unit_size):
    certifying both afresh took 4-5 s a dimension here, and is done for n <= 5 by
    test_shipped_coefficients_are_certified_as_recorded and for every n, with this whole
    comparison, by benchmarks/bench_certify.py."""
    system = tv.ChainSystem(n)
    exp_f = tv.chain_transverse_function(n)
    prod_f = tv.chain_transverse_function(n, construction="product")
    assert exp_f.construction == "exponential" and prod_f.construction == "product"
    records = certified_records()
    cert_e, cert_p = records["exponential"][n], records["product"][n]
    assert coefficient_digest(exp_f) == cert_e["sha256"]
    assert coefficient_digest(prod_f) == cert_p["sha256"]
    assert cert_e["holds"]
    assert cert_e["min_singular_value"] > 2 * cert_p["min_singular_value"]

    def gain(f, alpha):
        Hp = np.linalg.pinv(tv.transversality_matrix(system, f, alpha))
        return np.linalg.svd(Hp[..., :2, :], compute_uv=False)[..., 0]

    def sup_gain(f):  # the grid alone misses the peaks at n = 7; refine them
        return -tv.functions.torus.torus_minimum(lambda a: -gain(f, a), n - 2,
                                                 points_per_axis=points, refine=6).value

    points = {5: 24, 6: 10, 7: 6}[n]
    exp_gain = sup_gain(exp_f)
    assert exp_gain < sup_gain(prod_f) / 2
    grid = tv.functions.torus.torus_grid(n - 2, points)
    entry = stored_coefficients("exponential")[n]
    # the stored sup (grid + refinement) is at least the grid maximum here, and the same
    # search's value to its refinement's spread
    assert entry["effort"] >= gain(exp_f, grid).max() * (1 - 1e-9)
    assert entry["effort"] == pytest.approx(exp_gain, rel=0.2)


def test_paper_recursion_at_n6_fails_where_the_product_holds():
    # Ratios mu_l / mu_{l-1} = 6: det H of Prop. 2's printed recursion changes sign on the
    # torus (so it is not transverse), while the untruncated product keeps its sign.
    mu = 0.8361309212797037 / 6.0 ** np.arange(3, -1, -1)
    grid = tv.functions.torus.torus_grid(4, 16)
    system = tv.ChainSystem(6)
    det_paper = np.linalg.det(tv.transversality_matrix(
        system, ChainTransverseFunction(mu, construction="paper"), grid))
    det_product = np.linalg.det(tv.transversality_matrix(system, ChainTransverseFunction(mu), grid))
    assert det_paper.min() < 0 < det_paper.max()
    assert det_product.min() > 0 or det_product.max() < 0
    assert tv.certify(system, ChainTransverseFunction(mu)).holds


def test_raw_sigma_min_of_a_graded_H_is_accurate():
    # diag-graded matrices: the SVD of H itself loses the small singular value, the
    # equilibrated inverse keeps it to relative precision.
    from transverse.functions.certify import matrix_scales, smallest_singular_value

    D = np.diag([1.0, 1e-6, 1e-12, 1e-18])
    Q = np.linalg.qr(np.random.default_rng(0).normal(size=(4, 4)))[0]
    H = (D @ Q)[None]
    exact = 1e-18  # singular values of D Q are those of D
    assert smallest_singular_value(H, matrix_scales(H))[0] == pytest.approx(exact, rel=1e-6)


def test_certificate_plot_draws_one_slice_per_angle(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    cert = tv.certify(tv.ChainSystem(4), tv.chain_transverse_function(4))
    ax = cert.plot()
    lines = ax.get_lines()
    assert len(lines) == 2 + 1  # one slice per angle and the certified minimum
    # Each slice passes through the worst angle, so its minimum is the certified one.
    assert min(line.get_ydata().min() for line in lines[:2]) == pytest.approx(
        cert.min_singular_value, rel=1e-2)
    ax.figure.savefig(tmp_path / "certificate.png")


@pytest.mark.parametrize("l", [4, 5, 6])
def test_schur_complement_of_prop2_recursion(l):
    # det H^l / det H^{l-1} = m^{l-1}/2 + m^{l-2} sin(a_l) A + m cos(a_l) B, with m = mu_l,
    # f = f^{l-1}, H = H^{l-1}, A = f_1 - f_{l-1} (H^-1)_{1,l-1}, B = f_{l-1} (H^-1)_{11}
    # (1-based). It is why the printed recursion needs |mu_l| large against A and B.
    rng = np.random.default_rng(l)
    mu = rng.uniform(0.3, 1.5, l - 2) * rng.choice([-1, 1], l - 2)
    alpha = rng.uniform(0, 2 * np.pi, (40, l - 2))
    prev = ChainTransverseFunction(mu[:-1], construction="paper")
    full = ChainTransverseFunction(mu, construction="paper")
    H_prev = tv.transversality_matrix(tv.ChainSystem(l - 1), prev, alpha[:, :-1])
    H_full = tv.transversality_matrix(tv.ChainSystem(l), full, alpha)
    f = prev.value(alpha[:, :-1])
    inv = np.linalg.inv(H_prev)
    m, a = mu[-1], alpha[:, -1]
    A = f[:, 0] - f[:, l - 2] * inv[:, 0, l - 2]
    B = f[:, l - 2] * inv[:, 0, 0]
    predicted = m ** (l - 1) / 2 + m ** (l - 2) * np.sin(a) * A + m * np.cos(a) * B
    np.testing.assert_allclose(np.linalg.det(H_full) / np.linalg.det(H_prev), predicted,
                               rtol=1e-8)


def test_the_exponential_search_returns_a_certified_unit_function_no_worse_than_its_start():
    """search_coefficients(construction="exponential") minimises the control gain from a
    start (here the stored n = 4 product mu, nu_l = mu_l^(l-2)); a short run must return a
    certified function of unit size whose gain is at most the start's (up to 2 %: the
    search scores on its own grid and the result is rescaled to its refined size)."""
    system = tv.ChainSystem(4)
    mu = np.array(stored_coefficients("product")[4]["mu"])
    start = ChainTransverseFunction(mu, construction="exponential")
    result = tv.search_coefficients(4, construction="exponential", maxiter=30,
                                    grid_budget=1_000)
    f = ChainTransverseFunction(result.mu, construction="exponential", nu=result.nu)
    assert result.holds and tv.certify(system, f).holds
    assert result.size == pytest.approx(1.0, abs=1e-6)
    assert result.control_gain == pytest.approx(tv.control_gain(system, f), rel=1e-9)
    assert start.size == pytest.approx(1.0, abs=1e-3)  # the start is of unit size too
    assert result.control_gain <= 1.02 * tv.control_gain(system, start)
    with pytest.raises(tv.ParameterError, match="control gain"):
        tv.search_coefficients(4, construction="exponential", score="raw")
