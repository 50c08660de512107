import numpy as np
import pytest

from adcs_planner.spacecraft import (Spacecraft, gyrostat_f, gyrostat_jacobians, load_spacecraft,
                                     perturbed_inertia, spacecraft_from_dict)


def test_table1_defaults(sc):
    np.testing.assert_array_equal(sc.J, np.diag([8.5, 8.5, 6.0]))
    assert sc.r_max == 0.8 and sc.u_max == 0.06
    np.testing.assert_allclose(sc.tau_max(), [0.1632, 0.1632, 0.0624])
    np.testing.assert_allclose(sc.J_inv @ sc.J, np.eye(3), atol=1e-15)
    np.testing.assert_array_equal(sc.perturbed().J, perturbed_inertia(sc.J))
    assert sc.perturbed().J[0, 0] == 15.0
    assert sc.with_inertia(np.eye(3)).A_r is not None


def test_file_validation_names_field(tmp_path, sc):
    good = sc.to_dict()
    for field, bad in [("J", [[1, 0], [0, 1]]), ("J", [[1, 2, 0], [0, 1, 0], [0, 0, 1]]),
                       ("A_r", [[1, 0, 0, 0]]), ("u_max", -1.0), ("r_max", "lots")]:
        with pytest.raises(ValueError, match=field):
            spacecraft_from_dict({**good, field: bad})
    with pytest.raises(ValueError, match="J_r"):
        spacecraft_from_dict({k: v for k, v in good.items() if k != "J_r"})
    import yaml
    p = tmp_path / "sc.yaml"
    p.write_text(yaml.safe_dump({**good, "u_max": 0.1}))
    assert load_spacecraft(p).u_max == 0.1


def test_jacobians_match_finite_differences(sc):
    rng = np.random.default_rng(3)
    x = rng.normal(size=(6, 11))
    u = rng.normal(size=(6, 4)) * 0.05
    A, B = gyrostat_jacobians(x, u, sc)
    eps = 1e-6
    I11, I4 = np.eye(11), np.eye(4)
    An = np.stack([(gyrostat_f(x + eps * I11[i], u, sc) - gyrostat_f(x - eps * I11[i], u, sc)) / (2 * eps)
                   for i in range(11)], axis=-1)
    Bn = np.stack([(gyrostat_f(x, u + eps * I4[i], sc) - gyrostat_f(x, u - eps * I4[i], sc)) / (2 * eps)
                   for i in range(4)], axis=-1)
    np.testing.assert_allclose(A, An, atol=1e-8)
    np.testing.assert_allclose(B, Bn, atol=1e-8)
    # a non-diagonal inertia too
    sc2 = sc.perturbed()
    A2, _ = gyrostat_jacobians(x, u, sc2)
    An2 = np.stack([(gyrostat_f(x + eps * I11[i], u, sc2) - gyrostat_f(x - eps * I11[i], u, sc2)) / (2 * eps)
                    for i in range(11)], axis=-1)
    np.testing.assert_allclose(A2, An2, atol=1e-8)


def test_gyrostat_conserves_total_momentum_and_unit_norm(sc):
    from scipy.integrate import solve_ivp
    x0 = np.r_[0, 0, 0, 1.0, 0.02, -0.01, 0.03, 0.1, -0.2, 0.05, 0.0]
    u = np.array([0.01, -0.02, 0.03, 0.0])
    sol = solve_ivp(lambda t, x: gyrostat_f(x, u, sc), (0, 20), x0, rtol=1e-11, atol=1e-12)
    from adcs_planner.quaternion import rotate
    xf = sol.y[:, -1]
    # inertial total angular momentum R(q) (J w + A_r r) is constant (no external torque)
    H0 = rotate(x0[:4], sc.J @ x0[4:7] + sc.A_r @ x0[7:])
    Hf = rotate(xf[:4], sc.J @ xf[4:7] + sc.A_r @ xf[7:])
    np.testing.assert_allclose(Hf, H0, atol=1e-8)
    assert abs(np.linalg.norm(xf[:4]) - 1.0) < 1e-8
    np.testing.assert_allclose(xf[7:], x0[7:] + 20 * u, atol=1e-9)
