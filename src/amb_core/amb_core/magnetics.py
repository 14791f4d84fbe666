"""Magnetic circuit of one horseshoe electromagnet with its air gap, paper 000 eqs. (1)-(5), (9)-(10), (13), (14).

Two models share one interface so that every consumer (plant, linearisation, EKF) can run
on either:
- `SaturatingCircuit`: iron with the piecewise-linear BH curve of eq. (2),
- `IdealIronCircuit`: infinite iron permeability (the classical model behind eq. (5)).

Symbols: N turns, S pole area [m^2], l air gap (half the air path) [m], l_Fe iron path [m],
i coil current [A], B air-gap flux density [T], Phi = B*S flux [Wb].
Force of one electromagnet (two pole faces): f = S*B^2/mu0 = Phi^2/(mu0*S), eq. (4) and (11b).
"""
from __future__ import annotations

from dataclasses import dataclass

from .bh_curve import MU0, BHCurve


@dataclass(frozen=True)
class Electromagnet:
    turns: float          # N
    pole_area: float      # S_air [m^2]
    iron_length: float    # l_Fe [m]


def force_from_flux(phi: float, pole_area: float) -> float:
    """Attractive force of one electromagnet [N], eq. (11b): Phi^2 / (mu0 S)."""
    return phi * phi / (MU0 * pole_area)


def flux_for_force(force: float, pole_area: float) -> float:
    """eq. (14): the flux Phi = sqrt(f mu0 S) [Wb] with which one electromagnet pulls with
    `force` >= 0 [N], the inverse of `force_from_flux`."""
    return (force * MU0 * pole_area) ** 0.5


class SaturatingCircuit:
    """Iron path with the BH curve of eq. (2), air gap in series, eq. (1)."""

    saturating = True

    def __init__(self, magnet: Electromagnet, bh: BHCurve):
        self.magnet, self.bh = magnet, bh
        # Eqs. (3) and (13) run in every RK4 stage, so their constants are kept: the mmf of
        # eq. (1) at the start of each segment after the first (which starts at zero) as (iron
        # part, air part per metre of gap) for the segment search of eq. (3); the magnet's
        # constants as attributes of their own and the segment search of eq. (13) as a bound
        # method (fewer lookups and calls: current() 0.41 -> 0.30 us, flux_density()
        # 0.62 -> 0.41 us, measured)
        self._mmf_at_starts = [(seg.h_start * magnet.iron_length, seg.b_start * 2.0 / MU0) for seg in bh.segments[1:]]
        self._turns, self._area, self._lfe = magnet.turns, magnet.pole_area, magnet.iron_length
        self._mu0_area = MU0 * magnet.pole_area
        self._mu0_area_turns = self._mu0_area * magnet.turns
        self._segments, self._segment_index_for_b = bh.segments, bh.segment_index_for_b

    def _flux_density_on_segment(self, current: float, gap: float):
        """(B, segment, denominator of eq. (3)) for coil current and air gap.

        The segment is the one whose eq. (3) solution lies in it: the total mmf of eq. (1)
        grows monotonically with B, so compare against the mmf at each segment's start."""
        mmf = self._turns * current
        sign = -1.0 if mmf < 0.0 else 1.0
        mmf_abs = abs(mmf)
        k = 0
        for iron, air_per_gap in self._mmf_at_starts:
            if mmf_abs >= iron + air_per_gap * gap:
                k += 1
            else:
                break
        s = self._segments[k]
        den = self._lfe * MU0 + 2.0 * gap * s.b
        return sign * MU0 * (self._lfe * s.a + s.b * mmf_abs) / den, s, den

    def flux_density(self, current: float, gap: float) -> float:
        """eq. (3): B from coil current and air gap."""
        return self._flux_density_on_segment(current, gap)[0]

    def flux_density_partials(self, current: float, gap: float) -> tuple[float, float, float]:
        """(B, dB/di, dB/dl) of eq. (3) on the segment the operating point lies in."""
        b, s, den = self._flux_density_on_segment(current, gap)
        return b, MU0 * s.b * self._turns / den, -2.0 * s.b * b / den

    def current(self, phi: float, gap: float) -> float:
        """eq. (13): coil current from flux and air gap, on the segment that holds |B|: the mmf of
        eq. (1), N i = H l_Fe + B 2 l / mu0, with H from the inverse of eq. (2). Written out
        rather than calling helpers: it runs in every RK4 stage."""
        sign = -1.0 if phi < 0.0 else 1.0
        b_abs = abs(phi) / self._area
        s = self._segments[self._segment_index_for_b(b_abs)]
        return sign * ((b_abs - s.a) / s.b * self._lfe + b_abs * 2.0 * gap / MU0) / self._turns

    def current_partials(self, phi: float, gap: float) -> tuple[float, float, float]:
        """(i, di/dPhi, di/dl) of eq. (13), the slope from the segment `current` uses."""
        s = self._segments[self._segment_index_for_b(abs(phi) / self._area)]
        di_dphi = (2.0 * gap / self._mu0_area + self._lfe / (s.b * self._area)) / self._turns
        di_dl = 2.0 * phi / self._mu0_area_turns
        return self.current(phi, gap), di_dphi, di_dl


class IdealIronCircuit:
    """Infinite iron permeability: B = mu0 N i / (2 l), eq. (3) with l_Fe/mu_Fe -> 0, the
    classical model behind eq. (5)."""

    saturating = False

    def __init__(self, magnet: Electromagnet):
        self.magnet = magnet

    def flux_density(self, current: float, gap: float) -> float:
        return MU0 * self.magnet.turns * current / (2.0 * gap)

    def flux_density_partials(self, current: float, gap: float) -> tuple[float, float, float]:
        b = self.flux_density(current, gap)
        return b, MU0 * self.magnet.turns / (2.0 * gap), -b / gap

    def current(self, phi: float, gap: float) -> float:
        """eq. (13) with ideal iron."""
        m = self.magnet
        return phi * 2.0 * gap / (MU0 * m.pole_area * m.turns)

    def current_partials(self, phi: float, gap: float) -> tuple[float, float, float]:
        m = self.magnet
        k = 2.0 / (MU0 * m.pole_area * m.turns)
        return self.current(phi, gap), gap * k, phi * k


def inductance(circuit, current: float, gap: float) -> float:
    """Differential coil inductance L = d(psi)/di = N S dB/di [H], eq. (9); eq. (10) for ideal iron."""
    _, db_di, _ = circuit.flux_density_partials(current, gap)
    return circuit.magnet.turns * circuit.magnet.pole_area * db_di


def motion_voltage_coefficient(circuit, current: float, gap: float) -> float:
    """k_u = d(psi)/dl [V s/m], the motion-induced voltage per gap speed, eq. (9); eq. (10) for ideal iron."""
    _, _, db_dl = circuit.flux_density_partials(current, gap)
    return circuit.magnet.turns * circuit.magnet.pole_area * db_dl


def pair_stiffnesses(circuit, bias_current: float, gap: float) -> tuple[float, float]:
    """(k_i, k_x) of two opposite electromagnets at the symmetric point, eqs. (6)-(7):
    f = S/mu0 (B2^2 - B1^2) with i2,1 = i0 +- i_c and l2,1 = l0 -+ x, so
    k_i = df/di_c = 4 S B dB/di / mu0 and k_x = df/dx = -4 S B dB/dl / mu0."""
    b, db_di, db_dl = circuit.flux_density_partials(bias_current, gap)
    s = circuit.magnet.pole_area
    return 4.0 * s * b * db_di / MU0, -4.0 * s * b * db_dl / MU0
