"""PTR engine: FOH discretization (eqs. 41-49) and the problem-definition API on small problems."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from adcs_planner.foh import foh_discretize
from adcs_planner.ptr import PTRProblem, PTRSettings, compile_problem, ptr_solve
from adcs_planner.quaternion import quat_normalize
from adcs_planner.spacecraft import gyrostat_f, gyrostat_f_jacobians, load_spacecraft
from adcs_planner.state import MOMENTUM, NU, NX, QUAT, RATE


@pytest.fixture(scope="module")
def sc():
    return load_spacecraft()


def _nominal(K, seed=0):
    rng = np.random.default_rng(seed)
    x = np.zeros((K, NX))
    x[:, QUAT] = quat_normalize(rng.normal(size=(K, 4)))
    x[:, RATE] = 0.05 * rng.normal(size=(K, 3))
    x[:, MOMENTUM] = 0.3 * rng.normal(size=(K, 4))
    return x, 0.05 * rng.normal(size=(K, NU))


@pytest.mark.parametrize("free_tf", [True, False])
def test_foh_matches_direct_integration(sc, free_tf):
    """x_k+1 from eq. 43 equals solve_ivp of the nonlinear dynamics with the FOH input: exactly at the
    nominal, and to second order for a perturbed (x, u, t_f)."""
    K, tf = 12, 15.0
    x, u = _nominal(K)
    d = foh_discretize(lambda a, b: gyrostat_f_jacobians(a, b, sc), x, u, tf, free_tf, n_substeps=6)
    h = 1.0 / (K - 1)
    rng = np.random.default_rng(1)
    for eps in (1e-3, 1e-4):
        X = x + eps * rng.normal(size=x.shape)
        U = u + eps * 0.1 * rng.normal(size=u.shape)
        T = tf * (1.0 + eps) if free_tf else tf
        pred = d.predict(X, U, T)
        errs = []
        for k in (0, 5, K - 2):
            def rhs(s, y, X=X, U=U, T=T, k=k):
                lam = (s - k * h) / h
                return T * gyrostat_f(y, (1 - lam) * U[k] + lam * U[k + 1], sc)
            sol = solve_ivp(rhs, (k * h, (k + 1) * h), X[k], rtol=1e-12, atol=1e-13)
            errs.append(np.abs(pred[k] - sol.y[:, -1]).max())
            if eps == 1e-3:
                sol0 = solve_ivp(lambda s, y, k=k: tf * gyrostat_f(y, (1 - (s - k * h) / h) * u[k]
                                                                     + ((s - k * h) / h) * u[k + 1], sc),
                                 (k * h, (k + 1) * h), x[k], rtol=1e-12, atol=1e-13)
                np.testing.assert_allclose(d.x_prop[k], sol0.y[:, -1], atol=1e-9)
        assert max(errs) < 50 * eps ** 2, (eps, errs)
    np.testing.assert_allclose(d.predict(x, u, tf), d.x_prop, atol=1e-12)   # exact at the nominal
    if not free_tf:
        assert np.all(d.Sigma == 0.0)


class DoubleIntegrator(PTRProblem):
    """Minimum-time rest-to-rest double integrator theta'' = a, |a| <= a_max: T = 2 sqrt(theta / a_max)."""
    nx, nu = 2, 1
    free_final_time = True

    def __init__(self, K, theta, a_max=1.0):
        self.K, self.theta, self.a_max = K, theta, a_max
        self.tf = 1.0

    def f(self, x, u):
        return np.stack([x[..., 1], u[..., 0]], axis=-1)

    def jacobians(self, x, u):
        n = x.shape[:-1]
        A = np.zeros(n + (2, 2))
        A[..., 0, 1] = 1.0
        B = np.zeros(n + (2, 1))
        B[..., 1, 0] = 1.0
        return A, B

    def scales(self):
        # t_f appears in all K trust-region terms: its scale should be of the order of t_f itself
        return np.array([self.theta, np.sqrt(self.theta)]), np.array([10.0 * self.a_max]), np.sqrt(self.theta)

    def define(self, sub):
        sub.handles["tf"] = sub.add_cost([sub.tf_col], 1.0)
        sub.add_bounds(sub.u_cols().ravel(), -self.a_max, self.a_max)
        sub.add_bounds([sub.tf_col], 0.01, 100.0)
        sub.handles["x0"] = sub.add_linear_eq(sub.x_cols(0)[:, None], 1.0, [0.0, 0.0])
        sub.handles["xf"] = sub.add_linear_eq(sub.x_cols(self.K - 1)[:, None], 1.0, [0.0, 0.0])

    def set_data(self, sub):
        sub.set_rhs(sub.handles["xf"], [self.theta, 0.0])

    def initial_guess(self):
        x = np.zeros((self.K, 2))
        x[:, 0] = np.linspace(0, self.theta, self.K)
        return x, np.zeros((self.K, 1)), 1.0


def test_engine_on_double_integrator_and_compiled_reuse():
    K = 31
    prob = DoubleIntegrator(K, theta=1.0)
    s = PTRSettings()
    sub = compile_problem(prob, s)
    res = ptr_solve(prob, s, sub=sub)
    assert res.converged and res.J_vc <= s.eps_vc and res.J_tr <= s.eps_tr
    assert abs(res.tf - 2.0) < 2e-3 and res.tf >= 2.0 - 1e-6          # FOH: slightly above the continuous 2
    assert np.abs(res.u).max() <= 1.0 + 1e-7
    h = res.history
    assert len(h) == res.iterations and all(r.t_solve > 0 and r.t_discretize > 0 for r in h)
    assert h[-1].defect < 1e-5 and h[0].defect > 1e-2      # the nominal of the last iteration is feasible
    # re-use the compiled structure with new data: theta = 4 -> T = 4
    prob4 = DoubleIntegrator(K, theta=4.0)
    res4 = ptr_solve(prob4, s, sub=sub)
    assert res4.converged and abs(res4.tf - 4.0) < 4e-3


def test_norm_trust_region_and_soc_cost():
    """eq. 52 literal (unsquared) trust region runs; an SOC cost term through add_norm_cost is honoured."""
    K = 21

    class Effort(DoubleIntegrator):
        free_final_time = False

        def __init__(self):
            super().__init__(K, theta=1.0)
            self.tf = 3.0

        def scales(self):
            return np.array([1.0, 1.0]), np.array([1.0]), 3.0

        def define(self, sub):
            sub.add_bounds(sub.u_cols().ravel(), -1.0, 1.0)
            sub.add_linear_eq(sub.x_cols(0)[:, None], 1.0, [0.0, 0.0])
            sub.handles["xf"] = sub.add_linear_eq(sub.x_cols(K - 1)[:, None], 1.0, [1.0, 0.0])
            uc = sub.u_cols()
            sub.handles["effort"], _ = sub.add_norm_cost(np.full(K, 1.0), uc, np.ones((K, 1, 1)),
                                                         np.zeros((K, 1)))

        def set_data(self, sub):
            pass

    for tr in ("quad", "norm"):
        res = ptr_solve(Effort(), PTRSettings(trust_region=tr, N_max=30))
        assert res.converged, tr
        # minimum sum |u_k| with theta = 1 in 3 s: u is bang-off-bang, the cost is a positive number
        assert res.cost > 0 and np.abs(res.x[-1] - [1.0, 0.0]).max() < 1e-6
