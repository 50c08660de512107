"""Orbit lowering (R < 1, coplanar) by the paper's reversal and scaling, on the 2D polar problem.

The lower orbit becomes r = 1 (DU' = R, TU' = R^1.5, a' = R^2 a), u is mirrored, and the problem is solved
backwards in time as a raising to 1/R with the mass growing from the final mass m_f = 1 + mdot tf, which
depends on the unknown tf (its sensitivity enters the tf column of the shooting Jacobian). The reported
costates are mapped back to the forward frame and normalized |lambda_r(0)| = 1 (lambda_r(0) = -1 comes out).
"""
from __future__ import annotations

import math

import numpy as np

from . import dynamics, models, problems
from .cases import PolarCase
from .dynamics import Thrust
from .trajectory import polar_trajectory, sample
from .transfer import burnout_time, mass_exhausted


class ReversedPolarCase(PolarCase):
    """The reversed, scaled raising to 1/R of an orbit lowering (module doc). P = (p, tf') with p the
    lower orbit's reversed (lambda_u, lambda_v) and tf' in TU' = R^1.5 TU (``tf_scale``)."""

    def __init__(self, req):
        super().__init__(req)
        R, mdot = self.radius, self.thrust.mdot
        self.time_unit = R ** 1.5                      # TU' / TU
        self.scaled_radius = 1.0 / R
        self.start = (1.0, -self.u_f * math.sqrt(R), self.v_f * math.sqrt(R))
        self.tf_scale = self.time_unit
        self.mdot_scaled = mdot * self.time_unit

    def thrust_for(self, tf_scaled):
        m_final = 1.0 + self.mdot_scaled * tf_scaled
        return Thrust(self.thrust.thrust * self.radius ** 2, -self.mdot_scaled, m_final)

    def problem(self, form="momentum"):
        return problems.polar_problem(self.scaled_radius, 0.0, math.sqrt(self.radius), self.thrust_for,
                                      start=self.start, dm_start_dtf=self.mdot_scaled)

    def guess_from_model(self):
        tf_scaled, m_final = 0.0, 1.0
        for _ in range(8):    # a(0) of the reversed problem depends on tf through the final mass
            g = models.model_guess(self.scaled_radius, self.thrust.thrust * self.radius ** 2 / m_final,
                                   self.req.spiral_tf)
            tf_scaled = g.tf
            m_final = 1.0 + self.mdot_scaled * tf_scaled
            if m_final <= 0.0:
                raise mass_exhausted("mdot", tf_scaled * self.time_unit, self.thrust.mdot)
        return np.array([g.lambda_u, g.lambda_v, g.tf]), g.region

    def guess_from_named(self, named):
        if "reversed_lambda_u" in named:
            return np.array([named["reversed_lambda_u"], named["reversed_lambda_v"],
                             float(named["tf"]) / self.time_unit])
        raise ValueError("initial_guess: orbit lowering needs reversed_lambda_u/v (a previous lowering solution)")

    def tf_max(self):
        return burnout_time(self.thrust.mdot) / self.time_unit

    def _forward_costates(self, lam_rev):
        """lambda = -M lambda~ with the unit scaling of the reversal (M flips u)."""
        R = self.radius
        lam = np.array([-lam_rev[0] / R, lam_rev[1] * math.sqrt(R), -lam_rev[2] * math.sqrt(R)])
        return lam

    def named(self, P):
        t, states = self._reversed_samples(P, 2)
        lam = self._forward_costates(states[3:6, -1])
        lam = lam / abs(lam[0])
        return {"lambda_r": float(lam[0]), "lambda_u": float(lam[1]), "lambda_v": float(lam[2])}

    def _reversed_samples(self, P, n):
        z0 = self.problem().initial_state(P[:-1])
        return sample(lambda z, a: dynamics.polar_rhs(z, a), z0, self.thrust_for(float(P[-1])), float(P[-1]),
                      n, theta=True)

    def trajectory(self, P, n):
        tau, states = self._reversed_samples(P, n)
        R, sq = self.radius, math.sqrt(self.radius)
        t = self.tf_scale * (float(P[-1]) - tau)
        lam = self._forward_costates(states[3:6])
        lam = lam / abs(lam[0, -1])
        fwd = np.vstack([R * states[0], -states[1] / sq, states[2] / sq, lam])
        theta = states[6, -1] - states[6]
        order = np.argsort(t)
        return polar_trajectory(t[order], fwd[:, order], theta[order], self.thrust.mass(t[order]))
