#!/usr/bin/python3
"""Discrete closed loop of the master admittance with the operator model, swept over the
operator population (docs/control.md "Coupled stability").

Per axis, free space (f_e = 0), linearised about the reference (x_ref = 0, no persistence, no
noise), 1 kHz:

  admittance (exact ZOH, rt_core::MassDamperStep):  x' = x + c1 v + c2 f,  v' = a v + g1 f
  actuation: the drive reaches the commanded pose one cycle later (docs/simulation.md), so the
             operator's hand is at x_hand(k) = x(k - 1)
  operator (hil_mocks::OperatorModel, stiffened K_e, intrinsic share i, delay d = tau / h):
     f(k) = -K_e [(1 - i) x_hand(k - d) + i x_hand(k)] - D [(1 - i) v_hand(k - d) + i v_hand(k)]

The state is (x, v) and their last d + 1 values; the loop is stable iff the spectral radius of
the companion matrix is < 1. Writes a PNG of the spectral radius over (tau, K_e) per assistance
law (master mass and damping) and intrinsic share, and prints the worst case per panel.

  scripts/stability_sweep.py [OUT.png]
"""
import math
import sys

import numpy as np

H = 0.001
# Master admittance per law (config/hard_drive.yaml, docs/control.md): M_n + M_a, D_n + D_a.
LAWS = {"none": (12.0, 70.0), "CT / CP": (12.0, 100.0), "CA": (10.0, 20.0)}


def zoh(m, d):
    z = -H * d / m
    if abs(z) < 1e-9:
        p1, p2 = 1.0, 0.5
    else:
        p1 = math.expm1(z) / z
        p2 = (math.expm1(z) - z) / (z * z)
    return math.exp(z), H / m * p1, H * p1, H * H / m * p2


def spectral_radius(m, d_adm, k, d_op, tau, share):
    a, g1, c1, c2 = zoh(m, d_adm)
    lag = int(round(tau / H)) + 1  # the reflex path sees x(k - 1 - d)
    n = 2 * (lag + 1)  # x(k), v(k), x(k-1), v(k-1), ..., x(k-lag), v(k-lag)
    # f(k) = sum over the state of coefficients: intrinsic on lag 1, reflex on lag `lag`.
    fx = np.zeros(n)
    fx[2 * 1] -= k * share
    fx[2 * 1 + 1] -= d_op * share
    fx[2 * lag] -= k * (1.0 - share)
    fx[2 * lag + 1] -= d_op * (1.0 - share)
    A = np.zeros((n, n))
    A[0, 0] = 1.0
    A[0, 1] = c1
    A[0] += c2 * fx
    A[1, 1] = a
    A[1] += g1 * fx
    for j in range(1, lag + 1):  # shift register
        A[2 * j, 2 * (j - 1)] = 1.0
        A[2 * j + 1, 2 * (j - 1) + 1] = 1.0
    return max(abs(np.linalg.eigvals(A)))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "stability_sweep.png"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    taus = np.linspace(0.05, 0.12, 15)
    # K_e: K in [150, 800] N/m, stiffened by up to max_stiffness_factor 3.
    stiffnesses = np.linspace(150.0, 2400.0, 16)
    damping = 30.0  # the population's least damped operator (worst case)
    shares = [0.0, 0.45]
    fig, axes = plt.subplots(len(shares), len(LAWS), figsize=(13, 7), sharex=True, sharey=True)
    for r, share in enumerate(shares):
        for c, (law, (m, d_adm)) in enumerate(LAWS.items()):
            rho = np.array([[spectral_radius(m, d_adm, k, damping, t, share) for t in taus]
                            for k in stiffnesses])
            ax = axes[r][c]
            im = ax.pcolormesh(taus * 1e3, stiffnesses, rho, vmin=0.99, vmax=1.01, cmap="RdBu_r",
                               shading="nearest")
            ax.contour(taus * 1e3, stiffnesses, rho, levels=[1.0], colors="k")
            unstable = int((rho >= 1.0).sum())
            ax.set_title(f"{law}: M {m:g} kg, D {d_adm:g} Ns/m, ι = {share:g}\n"
                         f"unstable {unstable}/{rho.size}, max ρ = {rho.max():.5f}", fontsize=9)
            print(f"law {law:8s} share {share:4.2f}: max rho {rho.max():.6f}, "
                  f"unstable {unstable}/{rho.size} (D_h = {damping:g} Ns/m)")
            if r == len(shares) - 1:
                ax.set_xlabel("reflex delay τ [ms]")
            if c == 0:
                ax.set_ylabel("stiffened operator K_e [N/m]")
    fig.colorbar(im, ax=axes, label="spectral radius ρ (≥ 1: unstable)")
    fig.savefig(out, dpi=110)
    # The population itself: every combination of its corners, with and without intrinsic share.
    print("corners (K_e = K * max_stiffness_factor, D_h, tau):")
    for share in (0.0, 0.45, 0.99):
        worst = 0.0
        for law, (m, d_adm) in LAWS.items():
            for k in (150.0, 800.0, 2400.0):
                for d_op in (30.0, 140.0):
                    for t in (0.05, 0.12):
                        worst = max(worst, spectral_radius(m, d_adm, k, d_op, t, share))
        print(f"  share {share:4.2f}: worst rho {worst:.6f} ({'stable' if worst < 1 else 'UNSTABLE'})")


if __name__ == "__main__":
    main()
