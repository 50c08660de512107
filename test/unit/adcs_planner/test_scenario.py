"""Scenario geometry: orbit, Sun-synchronism, Earth rotation, grids, access, the pointing frame."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from adcs_planner.quaternion import dcm_to_quat, quat_normalize, quat_to_dcm
from adcs_planner.scenario import (MU_EARTH, OMEGA_EARTH, R_EARTH, CircularOrbit, Region, Scenario,
                                   default_scenario_path, design_pass, ecef_to_eci, ecef_to_latlon, eci_to_ecef,
                                   geodetic_to_ecef, pointing_frame, pointing_frame_quaternion,
                                   scenario_from_dict, sso_inclination)


@pytest.fixture(scope="module")
def scen(scenario):
    return scenario                                   # the session's default scenario (conftest.py)


def test_orbit_radius_speed_period(scen):
    o = scen.orbit
    t = np.linspace(0.0, o.period, 97)
    r, v = o.state(t)
    a = R_EARTH + 710e3
    assert np.allclose(np.linalg.norm(r, axis=1), a, rtol=1e-12)
    assert np.allclose(np.linalg.norm(v, axis=1), math.sqrt(MU_EARTH / a), rtol=1e-12)
    assert np.allclose(np.sum(r * v, axis=1), 0.0, atol=1e-3 * a)          # circular
    assert o.period == pytest.approx(2 * math.pi * math.sqrt(a ** 3 / MU_EARTH))
    assert 98.0 * 60 < o.period < 100.0 * 60                                 # ~98.9 min at 710 km
    assert np.allclose(r[0], r[-1], atol=1e-3)                               # closes after one period
    # velocity is the time derivative of position
    dt = 1e-3
    r1, _ = o.state(0.5 + dt)
    r0, _ = o.state(0.5 - dt)
    assert np.allclose((r1 - r0) / (2 * dt), o.state(0.5)[1], rtol=1e-6)


def test_inclination_and_sso(scen):
    i_sso = math.degrees(sso_inclination(710e3))
    assert 98.0 < i_sso < 98.5                                               # 98.2 deg (J2)
    assert math.degrees(scen.orbit.inc) == pytest.approx(98.5)
    r, v = scen.orbit.state(np.array([0.0, 100.0]))
    n = np.cross(r[0], v[0])
    assert math.degrees(math.acos(n[2] / np.linalg.norm(n))) == pytest.approx(98.5, abs=1e-9)
    # with J2 the node of the SSO inclination turns with the Sun: 360 deg per tropical year
    o = CircularOrbit(altitude=710e3, inc=sso_inclination(710e3), j2=True)
    d_raan, _ = o.rates()
    assert math.degrees(d_raan) * 86400 * 365.2422 == pytest.approx(360.0, rel=1e-6)


def test_earth_rotation_ecef_eci():
    p = geodetic_to_ecef(0.0, 0.0)
    assert np.allclose(p, [R_EARTH, 0, 0])
    quarter = (math.pi / 2) / OMEGA_EARTH
    assert np.allclose(ecef_to_eci(p, quarter), [0, R_EARTH, 0], atol=1e-6)
    assert np.allclose(eci_to_ecef(ecef_to_eci(p, 1234.0, 0.3), 1234.0, 0.3), p, atol=1e-6)
    lat, lon = ecef_to_latlon(geodetic_to_ecef(math.radians(25.6), math.radians(85.1), 0.0))
    assert math.degrees(lat) == pytest.approx(25.6, abs=1e-7)
    assert math.degrees(lon) == pytest.approx(85.1, abs=1e-9)


def test_design_pass_goes_over_anchor():
    lat, lon = math.radians(24.6), math.radians(88.2)
    o = design_pass(lat, lon, 300.0, 710e3, math.radians(98.5))
    sc = Scenario(orbit=o, regions=[Region("x", lat, lon)])
    la, lo = sc.subsatellite_latlon(np.array([299.0, 300.0, 301.0]))
    assert math.degrees(la[1]) == pytest.approx(24.6, abs=0.3)              # geodetic vs geocentric
    assert math.degrees(lo[1]) == pytest.approx(88.2, abs=1e-6)
    assert la[2] < la[0]                                                     # descending


def test_default_regions_grid_and_window(scen):
    gp = scen.ground_points()
    assert len(scen.regions) == 6
    assert scen.n_points == 6 * 121
    # 11 x 11 grid, 8 km neighbours (80 km x 80 km region)
    e = gp["ecef"][gp["region"] == 0].reshape(11, 11, 3)
    d_row = np.linalg.norm(np.diff(e, axis=0), axis=-1)
    d_col = np.linalg.norm(np.diff(e, axis=1), axis=-1)
    assert np.allclose(d_row, 8000.0, rtol=0.01) and np.allclose(d_col, 8000.0, rtol=0.01)
    # every region is accessible in the 600-s window; the cluster's access spans ~9-10 minutes
    acc = scen.region_access()
    assert all(np.isfinite(a[0]) for a in acc)
    t0, t1 = scen.window()
    assert scen.horizon == 600.0 and scen.K == 601
    assert 0.0 <= t0 and t1 <= 600.0 and t1 - t0 > 480.0


def test_access_logic():
    lat, lon = math.radians(10.0), math.radians(20.0)
    o = design_pass(lat, lon, 100.0, 710e3, math.radians(98.5))
    sc = Scenario(orbit=o, regions=[Region("x", lat, lon)], horizon=600.0, K=601, grid_n=1,
                  min_elevation=math.radians(15.0), max_off_nadir=math.radians(30.0))
    geo = sc.geometry()
    k = int(np.argmin(geo["off_nadir"][0]))
    assert abs(k - 100) <= 2 and geo["access"][0, k]
    assert math.degrees(geo["elevation"][0, k]) > 85.0
    # access exactly where both limits hold, and it is lost far along the track
    both = (geo["elevation"] >= sc.min_elevation) & (geo["off_nadir"] <= sc.max_off_nadir)
    assert np.array_equal(geo["access"], both)
    assert not geo["access"][0, -1]
    # off-nadir limit is the binding one here: at the edge, off-nadir ~ 30 deg, elevation well above 15
    edge = np.flatnonzero(geo["access"][0])[[0, -1]]
    assert np.all(np.degrees(geo["off_nadir"][0, edge]) <= 30.0)
    assert np.all(np.degrees(geo["off_nadir"][0, edge + [-1, 1]]) > 29.0)
    # geometric consistency: off-nadir + elevation + Earth central angle = 90 deg (sphere, approx.)
    r, _ = sc.sat_state()
    g = sc.gp_eci()[0]
    lam = np.arccos(np.sum(r * g, axis=1) / np.linalg.norm(r, axis=1) / np.linalg.norm(g, axis=1))
    tot = np.degrees(geo["off_nadir"][0] + geo["elevation"][0] + lam)
    assert np.allclose(tot[geo["access"][0]], 90.0, atol=0.25)


def test_pointing_frame_orthonormal_and_towards_target(scen):
    q = scen.pointing_quaternions()
    geo = scen.geometry()
    r, v = scen.sat_state()
    R = quat_to_dcm(q[::37, ::13])
    los = geo["los"][::37, ::13]
    assert np.allclose(np.linalg.norm(q, axis=-1), 1.0)
    assert np.allclose(np.einsum("...ji,...jk->...ik", R, R), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    assert np.allclose(R[..., :, 2], los, atol=1e-12)                        # body z -> target
    h = np.cross(r, v)[::13]
    assert np.allclose(np.einsum("ntj,tj->nt", R[..., :, 0], h), 0.0, atol=1e-6 * np.linalg.norm(h[0]))
    assert np.all(np.einsum("ntj,tj->nt", R[..., :, 0], v[::13]) > 0.0)      # x towards the motion
    # sign continuity in time
    assert np.all(np.sum(q[:, 1:] * q[:, :-1], axis=-1) > 0.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda a: np.linalg.norm(a) > 1e-3))
def test_dcm_to_quat_inverts_quat_to_dcm(a):
    q = quat_normalize(np.array(a))
    q2 = dcm_to_quat(quat_to_dcm(q))
    assert min(np.linalg.norm(q2 - q), np.linalg.norm(q2 + q)) < 1e-9


def test_pointing_frame_nadir_case():
    r = np.array([7e6, 0, 0])
    v = np.array([0, 7.5e3, 0])
    R = pointing_frame(-r, r, v)
    assert np.allclose(R, [[0, 0, -1], [1, 0, 0], [0, -1, 0]])               # x = v, z = nadir, y = -h
    q = pointing_frame_quaternion(-r, r, v)
    assert np.allclose(quat_to_dcm(q), R)


def _default_yaml() -> dict:
    import yaml
    return yaml.safe_load(default_scenario_path().read_text())


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["orbit"].update(altitude_m="high"), "orbit.altitude_m: must be a number, got 'high'"),
    (lambda d: d["orbit"].update(altitud_m=7e5), "orbit.altitud_m: unknown key (did you mean 'altitude_m'?)"),
    (lambda d: d["orbit"]["pass_over"].pop("lon_deg"), "orbit.pass_over.lon_deg: is missing"),
    (lambda d: d["orbit"].update(j2="false"), "orbit.j2: must be true or false, got 'false'"),
    (lambda d: d["window"].update(K=1), "window.K: must be in [2, 5001], got 1"),
    (lambda d: d["window"].update(K=600.5), "window.K: must be an integer, got 600.5"),
    (lambda d: d["grid"].update(alignment="east"), "grid.alignment: must be one of ('track', 'north'), got 'east'"),
    (lambda d: d["regions"][2].pop("lat_deg"), "regions[2].lat_deg: is missing"),
    (lambda d: d["regions"][0].update(lat=1.0), "regions[0].lat: unknown key (did you mean 'lat_deg'?)"),
    (lambda d: d.update(regions=[]), "regions: must be a non-empty list"),
    (lambda d: d["access"].update(max_off_nadir_deg=None), "access.max_off_nadir_deg: must be a number, got None"),
    (lambda d: d.update(windows={}), "windows: unknown key (did you mean 'window'?)"),
])
def test_yaml_errors_name_the_field(edit, message):
    data = _default_yaml()
    edit(data)
    with pytest.raises(ValueError) as err:
        scenario_from_dict(data, source="bad.yaml")
    assert str(err.value).startswith("bad.yaml: ") and message in str(err.value), str(err.value)


def test_yaml_defaults_and_explicit_orbit():
    data = _default_yaml()
    sc = scenario_from_dict(data, source="config/x.yaml")
    assert (sc.name, sc.K, sc.grid_n, sc.grid_alignment) == ("ganges-brahmaputra-6", 601, 11, "track")
    del data["name"], data["window"]["K"]
    data["orbit"] = {"raan_deg": 10.0, "u0_deg": 20.0}
    sc = scenario_from_dict(data, source="config/x.yaml")
    assert sc.name == "x" and sc.K == 601                                  # K from the horizon, 1-s nodes
    assert sc.orbit.altitude == 710e3 and sc.orbit.raan == pytest.approx(math.radians(10.0))
