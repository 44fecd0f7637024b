"""Kinematics of the forwarder-cabin damping rig: four parallel cylinders between two frames.

Source: seeds/003_151758862a67d8c1.txt (Uzunoglu, "Active damping of a forwarder cabin", KTH
MSc thesis MMK 2016:13), sec. 3.2.4, eqs. 17-27, fig. 13.  The frames are w wide (roll lever)
and l long (pitch lever); cylinder i sits at a corner, its position z_i measured from
mid-stroke (sec. 3.2.2, fig. 10).  The relative pose of the upper frame is heave z, roll
theta and pitch phi "between the frames"; the cylinders are taken parallel and the motions
decoupled, as the thesis does.

Reading of the garbled text.  Only eq. 17 (z4) survives the PDF extraction of the exact
forward map; eqs. 14-16 are rebuilt from the small-angle set (eqs. 21-24) with sin in place of
the angle, which is the only reading consistent with eq. 17 and with the exact inverse
(eqs. 18-20):

    z1 = z + (w/2) sin(theta) - (l/2) sin(phi)        z3 = z - (w/2) sin(theta) + (l/2) sin(phi)
    z2 = z + (w/2) sin(theta) + (l/2) sin(phi)        z4 = z - (w/2) sin(theta) - (l/2) sin(phi)

    z = (z1 + z3) / 2,  theta = arcsin((z2 - z3) / w),  phi = arcsin((z2 - z1) / l)

Every function works on floats and CasADi symbols alike; ``exact=False`` gives eqs. 21-27.
"""
from __future__ import annotations

import casadi as ca

# corner signs (roll lever +-w/2, pitch lever +-l/2) of cylinders 1..4, eqs. 17 and 21-24
ROLL_SIGNS = (1.0, 1.0, -1.0, -1.0)
PITCH_SIGNS = (-1.0, 1.0, 1.0, -1.0)
N_CYLINDERS = 4


def _lever(angle, exact):
    return ca.sin(angle) if exact else angle


def cylinder_positions(width_m, length_m, heave_m, roll_rad, pitch_rad, exact=True):
    """Cylinder positions z_1..z_4 from mid-stroke [m] (eqs. 14-17 exact, 21-24 small angle).

    Parameters
    ----------
    width_m, length_m : frame width w and length l between cylinder axes [m]
    heave_m, roll_rad, pitch_rad : relative pose of the upper frame (z [m], theta, phi [rad])
    exact : True for the sine form (eqs. 14-17), False for the small-angle form (eqs. 21-24)
    """
    r = width_m / 2.0 * _lever(roll_rad, exact)
    s = length_m / 2.0 * _lever(pitch_rad, exact)
    return [heave_m + sr * r + sp * s for sr, sp in zip(ROLL_SIGNS, PITCH_SIGNS)]


def relative_pose(width_m, length_m, positions_m, exact=True):
    """(z [m], theta [rad], phi [rad]) from cylinders 1-3 (eqs. 18-20 exact, 25-27 small angle)."""
    z1, z2, z3 = positions_m[0], positions_m[1], positions_m[2]
    roll_sine, pitch_sine = (z2 - z3) / width_m, (z2 - z1) / length_m
    if exact:
        return (z1 + z3) / 2.0, ca.asin(roll_sine), ca.asin(pitch_sine)
    return (z1 + z3) / 2.0, roll_sine, pitch_sine


def cylinder_jacobian(width_m, length_m, roll_rad, pitch_rad, exact=True):
    """d z_i / d (z, theta, phi): the 4 x 3 matrix J with cylinder velocities = J pose rates.

    Its transpose maps cylinder forces to the generalised forces (heave force, roll and pitch
    moments) on the upper frame by virtual work, so the kinematics and the statics share one
    expression.  At zero angles both forms give the constant matrix of eqs. 21-24.
    """
    dr = width_m / 2.0 * (ca.cos(roll_rad) if exact else 1.0)
    dp = length_m / 2.0 * (ca.cos(pitch_rad) if exact else 1.0)
    return ca.vertcat(*[ca.horzcat(1.0, sr * dr, sp * dp) for sr, sp in zip(ROLL_SIGNS, PITCH_SIGNS)])


def max_roll_rad(width_m, stroke_m, exact=True):
    """Largest roll at zero heave and pitch: one side fully out, the other fully in.

    sin(theta_max) = stroke / w (eq. 19 with z2 - z3 = stroke); small angle: stroke / w.
    The thesis quotes 11 deg for its rig (sec. 3.2.4).
    """
    ratio = stroke_m / width_m
    return ca.asin(ratio) if exact else ratio


def max_pitch_rad(length_m, stroke_m, exact=True):
    """Largest pitch at zero heave and roll (eq. 20); 6 deg on the thesis's rig (sec. 3.2.4)."""
    ratio = stroke_m / length_m
    return ca.asin(ratio) if exact else ratio


def stroke_margin_m(width_m, length_m, stroke_m, heave_m, roll_rad, pitch_rad, exact=True):
    """Smallest distance of any cylinder to its end stop [m]; negative outside the envelope."""
    half = stroke_m / 2.0
    positions = cylinder_positions(width_m, length_m, heave_m, roll_rad, pitch_rad, exact)
    margin = half - ca.fabs(positions[0])
    for zi in positions[1:]:
        margin = ca.fmin(margin, half - ca.fabs(zi))
    return margin
