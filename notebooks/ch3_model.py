# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Chapter 3: the grillage model, restored and verified
#
# The thesis's chapter 3 describes the program of Liu (1996): a grillage of girders and slab
# strips (3.1), random road profiles (3.2), a 3-D tractor-semitrailer (3.3) and Newmark time
# stepping of the coupled system (3.4). Most of its equations did not survive the text
# extraction of the thesis (only their numbers and fragments did). This chapter writes each one
# out again, says where the library (`grillage_lib`) implements it, and then checks the
# implementation against something independent of it: closed-form solutions, an independent
# ODE solver, OpenSees, and convergence under mesh and time-step refinement.
#
# **Reading it.** Equations carry the thesis's numbers. Every table and figure below is made by
# the code cell above it and written to `results/tables/` and `results/figures/` (names
# `table_3_*.csv`, `fig_3_*.png`; `fig_3_5.png` is the thesis's Figure 3.5).
# **Rerunning it.** `make ch3` (defaults) or `make ch3 PARAMS="-p speed_mph 45"` (a run of
# its own under `results/runs/`).

# %% tags=["parameters"]
results_dir = "results"      # tables/ and figures/ go here (relative to the repository root)
quick = False                # True: fewer cases (CI); the same code paths
bridge_file = "data/bridges/i287_span_092ft.toml"          # thesis chapter 4 bridge
vehicle_file = "data/vehicles/hs20_tractor_semitrailer.toml"  # thesis 3.3 and 5.2 vehicle
speed_mph = 60.0             # thesis 5.2: every chapter-5 run is at 60 mph
roughness = "A"              # ISO 8608 class (the thesis gives none; ch4 calibrates on A, ch5 uses B)
seed = 1                     # road profile seed
dt_s = 0.001                 # thesis 3.4.2: a time step of 0.001 s
mesh_n_long = [4, 8, 16, 32, 64]                   # mesh study: elements per girder line
time_steps_s = [0.004, 0.002, 0.001, 0.0005, 0.00025]  # time-step study
fryba_alphas = [0.05, 0.15, 0.3, 0.5]              # speed parameters v / (2 f1 L)
road_length_ft = 1000.0      # length of the Figure 3.5 profile
residual_f1_hz = [2.0, 3.0, 5.0, 10.0, 20.0, 30.0]  # long-span study: first frequencies
residual_mass_ratios = [0.05, 0.15, 0.3]           # long-span study: vehicle / span mass

# %%
if quick:
    mesh_n_long = [4, 8, 16, 32]
    time_steps_s = [0.004, 0.002, 0.001]
    fryba_alphas = [0.15, 0.5]
    road_length_ft = 400.0
    residual_f1_hz = [2.0, 20.0]
    residual_mass_ratios = [0.15]

# %% [markdown]
# Set-up: the repository root, the output folders, and two writers that replace a file only
# when its content changes (so that `make` sees unchanged results as unchanged).

# %% tags=["hide-input"]
import io
import os
import time
import warnings
from contextlib import contextmanager

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from IPython.display import Markdown, display

from thesis import ResultsFolder

results = ResultsFolder(results_dir)   # tables/ and figures/, written only when changed
ROOT, OUT, TABLES, FIGURES = results.root, results.out, results.tables, results.figures
save_table, save_figure = results.save_table, results.save_figure
ResultsFolder.book_style()


@contextmanager
def quiet_native_output():
    """Silence OpenSees's progress messages (printed from C++ to the process's stdout/stderr
    and through Python's streams)."""
    import sys
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
        old = sys.stdout, sys.stderr
        sys.stdout = sys.stderr = io.StringIO()
        try:
            yield
        finally:
            sys.stdout, sys.stderr = old
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


t_start = time.perf_counter()

# %% [markdown]
# ## 3.1 The slab-on-girder grillage
#
# Girders become longitudinal members on their centre lines; the slab becomes transverse
# strips ("planks") between them. A longitudinal member's torsion constant adds the girder's
# and its own slab strip's (the slab resists torque in both directions):
#
# $$ J_T = J_g + J_{slab}, \qquad J_{slab} = \frac{b d^3}{6} \tag{3.1, 3.2} $$
#
# For a compact section Saint-Venant's approximation, and for a rectangle $b \times d$
# (eq. 3.3 with $A = bd$, $I_p = bd(b^2+d^2)/12$), and a thin one ($b \ge 5d$):
#
# $$ J_g \approx \frac{A^4}{4\pi^2 I_p} \tag{3.3} $$
# $$ J = \frac{3\, b^3 d^3}{\pi^2 (b^2+d^2)} \tag{3.4} $$
# $$ J = \frac{b d^3}{3} \tag{3.5} $$
#
# (3.4 is restored by substituting the rectangle into 3.3; only its parenthesis survives.) An
# I-shape is summed from its rectangles. The transverse strips of width $b$ and thickness $d$:
#
# $$ I_b = \frac{b d^3}{12}, \qquad J_b = \frac{b d^3}{6} \tag{3.6, 3.7} $$
#
# The library: `grillage_lib/files/engineering.py` (composite girder lines, eqs. 3.1-3.5),
# `grillage_lib/grid.py` (strips, eqs. 3.6-3.7). The member properties it computes for the
# I-287 bridge (its reconstruction is in the appendix):

# %%
from grillage_lib.assembly import assemble
from grillage_lib.files.bridge_file import load_bridge
from grillage_lib.units import IN, FT, KIP, MPH, to_us

bridge = load_bridge(ROOT / bridge_file)
model = assemble(bridge)
members = pd.DataFrame([{
    "girder": g.name, "y_in": g.y_m / IN,
    "I_in4": to_us(g.I_m4, "inertia_in4"), "J_in4": to_us(g.J_m4, "inertia_in4"),
    "mass_lb_ft": g.mass_kg_m / 1.48816394, "z_na_in": g.z_na_m / IN,
} for g in bridge.girders])
save_table(members, "table_3_members")
display(Markdown(f"**{bridge.name}**: span {bridge.span_m / FT:.2f} ft, "
                 f"{bridge.n_girders} girder lines, {model.grid.n_sections} cross-sections, "
                 f"{model.n_free} free DOFs, total mass {model.total_mass_kg / 1000:.1f} t"))
members

# %% [markdown]
# The grillage itself (thesis Figure 3.1 is a drawing of a generic one; this is the I-287's):

# %%
g = model.grid
fig, ax = plt.subplots(figsize=(9, 3.6))
for (n1, n2), kind in zip(g.mem_nodes, g.mem_kind):
    p = g.node_xy[[n1, n2]] / FT
    ax.plot(p[:, 0], p[:, 1], "-", color="C0" if kind == 0 else "C1",
            lw=1.6 if kind == 0 else 0.6)
ax.plot(g.node_xy[:, 0] / FT, g.node_xy[:, 1] / FT, "k.", ms=2)
for k, gl in enumerate(bridge.girders):
    ax.annotate(gl.name, (bridge.span_m / FT + 1, gl.y_m / FT), va="center", fontsize=8)
ax.axhline(bridge.deck_left_y_m / FT, color="0.5", ls="--", lw=0.8)
ax.axhline(bridge.deck_right_y_m / FT, color="0.5", ls="--", lw=0.8)
ax.set(xlabel="x along the span (ft)", ylabel="y across (ft)", aspect="equal",
       title="I-287 grillage: girder members (blue), slab strips (orange), deck edges (dashed)")
save_figure(fig, "fig_3_grid")

# %% [markdown]
# ### 3.1.3-3.1.5 Element matrices
#
# In the local axes of a member of length $L$ (node DOFs: twist $\theta_x$, bending slope
# $\theta_y$, deflection $w$, thesis Figure 3.3), bending (Euler-Bernoulli) and St Venant
# torsion combine into
#
# \begin{equation}
# [K_L] = \begin{bmatrix}
# \frac{GJ}{L} & 0 & 0 & -\frac{GJ}{L} & 0 & 0 \\
# 0 & \frac{4EI}{L} & \frac{6EI}{L^2} & 0 & \frac{2EI}{L} & -\frac{6EI}{L^2} \\
# 0 & \frac{6EI}{L^2} & \frac{12EI}{L^3} & 0 & \frac{6EI}{L^2} & -\frac{12EI}{L^3} \\
# -\frac{GJ}{L} & 0 & 0 & \frac{GJ}{L} & 0 & 0 \\
# 0 & \frac{2EI}{L} & \frac{6EI}{L^2} & 0 & \frac{4EI}{L} & -\frac{6EI}{L^2} \\
# 0 & -\frac{6EI}{L^2} & -\frac{12EI}{L^3} & 0 & -\frac{6EI}{L^2} & \frac{12EI}{L^3}
# \end{bmatrix} \tag{3.8}
# \end{equation}
#
# the consistent mass ($m$ per length, $I_0$ the polar mass moment of inertia per length)
#
# \begin{equation}
# [M_L] = \frac{mL}{420} \begin{bmatrix}
# \frac{140 I_0}{m} & 0 & 0 & \frac{70 I_0}{m} & 0 & 0 \\
# 0 & 4L^2 & 22L & 0 & -3L^2 & 13L \\
# 0 & 22L & 156 & 0 & -13L & 54 \\
# \frac{70 I_0}{m} & 0 & 0 & \frac{140 I_0}{m} & 0 & 0 \\
# 0 & -3L^2 & -13L & 0 & 4L^2 & -22L \\
# 0 & 13L & 54 & 0 & -22L & 156
# \end{bmatrix} \tag{3.9}
# \end{equation}
#
# or the lumped mass $[M_{lump}] = \frac{mL}{2}\,\mathrm{diag}(I_0/m, 0, 1, I_0/m, 0, 1)$
# (3.10), and the rotation from global to local axes by the member's angle $\theta$:
#
# \begin{equation}
# [T] = \begin{bmatrix}
# \cos\theta & \sin\theta & 0 & 0 & 0 & 0 \\
# -\sin\theta & \cos\theta & 0 & 0 & 0 & 0 \\
# 0 & 0 & 1 & 0 & 0 & 0 \\
# 0 & 0 & 0 & \cos\theta & \sin\theta & 0 \\
# 0 & 0 & 0 & -\sin\theta & \cos\theta & 0 \\
# 0 & 0 & 0 & 0 & 0 & 1
# \end{bmatrix}, \qquad [K] = \sum [T]^T [K_L] [T] \tag{3.11}
# \end{equation}
#
# The library (`grillage_lib/elements.py`) orders a node's local DOFs $(w, \theta_x, \phi)$
# with $\phi = dw/dx'$; the check below writes eqs. 3.8 and 3.9 out literally, maps them to
# that order, and compares, then checks what any correct element must satisfy: symmetry, no
# force under rigid-body motion in any direction, and the member's total mass.

# %%
from grillage_lib.elements import local_mass, local_stiffness, to_global, transformation


def thesis_K(L, EI, GJ):            # eq. 3.8, DOF order (theta_x, theta_y, w) at each end
    a, b, c, t = EI / L, EI / L**2, EI / L**3, GJ / L
    return np.array([[t, 0, 0, -t, 0, 0], [0, 4 * a, 6 * b, 0, 2 * a, -6 * b],
                     [0, 6 * b, 12 * c, 0, 6 * b, -12 * c], [-t, 0, 0, t, 0, 0],
                     [0, 2 * a, 6 * b, 0, 4 * a, -6 * b],
                     [0, -6 * b, -12 * c, 0, -6 * b, 12 * c]])


def thesis_M(L, m, I0):             # eq. 3.9
    r = I0 / m
    return m * L / 420 * np.array([
        [140 * r, 0, 0, 70 * r, 0, 0], [0, 4 * L**2, 22 * L, 0, -3 * L**2, 13 * L],
        [0, 22 * L, 156, 0, -13 * L, 54], [70 * r, 0, 0, 140 * r, 0, 0],
        [0, -3 * L**2, -13 * L, 0, 4 * L**2, -22 * L], [0, 13 * L, 54, 0, -22 * L, 156]])


# thesis order (theta_x, theta_y, w) -> library order (w, t, phi): a permutation, the
# thesis's theta_y being the slope phi = dw/dx of the library (same sign in both matrices)
P = np.zeros((6, 6))
for node in (0, 3):
    P[node + 0, node + 2] = 1        # w
    P[node + 1, node + 0] = 1        # t = theta_x
    P[node + 2, node + 1] = 1        # phi = theta_y
L_, EI_, GJ_, m_, I0_ = 2.7, 3.1e9, 4.0e8, 2300.0, 950.0
rows = []
k_lib, k_th = local_stiffness(L_, EI_, GJ_), P @ thesis_K(L_, EI_, GJ_) @ P.T
m_lib, m_th = local_mass(L_, m_, I0_), P @ thesis_M(L_, m_, I0_) @ P.T
rows.append(("eq 3.8 written out vs library", np.abs(k_lib - k_th).max() / np.abs(k_th).max(), 1e-14))
rows.append(("eq 3.9 written out vs library", np.abs(m_lib - m_th).max() / np.abs(m_th).max(), 1e-14))
alpha = 0.37
Kg = to_global(k_lib, alpha)
rows.append(("K global symmetric", np.abs(Kg - Kg.T).max() / np.abs(Kg).max(), 1e-14))
T = transformation(alpha)
rows.append(("T orthogonal: |T^T T - 1|", np.abs(T.T @ T - np.eye(6)).max(), 1e-14))
# rigid-body motions in global DOFs (w, rx, ry): translation, rotation about x and about y
xy = np.array([[0.0, 0.0], [L_ * np.cos(alpha), L_ * np.sin(alpha)]])
for name, fn in [("translation", lambda x, y: (1.0, 0.0, 0.0)),
                 ("rotation about x", lambda x, y: (y, 1.0, 0.0)),
                 ("rotation about y", lambda x, y: (-x, 0.0, 1.0))]:
    u = np.concatenate([fn(*p) for p in xy])
    rows.append((f"rigid {name}: |K u| / |K|", np.abs(Kg @ u).max() / np.abs(Kg).max(), 1e-12))
Mlump = local_mass(L_, m_, I0_, lumped=True)
mass_cons = np.ones(2) @ m_lib[np.ix_([0, 3], [0, 3])] @ np.ones(2)
rows.append(("consistent mass: total / (m L) - 1", mass_cons / (m_ * L_) - 1, 1e-14))
rows.append(("lumped mass eq 3.10: total / (m L) - 1", (Mlump[0, 0] + Mlump[3, 3]) / (m_ * L_) - 1, 1e-14))
checks = pd.DataFrame(rows, columns=["check", "value", "tolerance"])
checks["passes"] = checks["value"].abs() <= checks["tolerance"]
save_table(checks, "table_3_element_checks")
assert checks["passes"].all(), checks
checks

# %% [markdown]
# ### 3.1.6 Damping
#
# Damping proportional to mass and stiffness (Caughey series; Clough and Penzien 1975):
#
# $$ [C] = [M] \sum_i a_i \left([M]^{-1}[K]\right)^i \tag{3.12} $$
# $$ \xi_n = \frac{1}{2} \sum_i a_i\, \omega_n^{2i-1} \tag{3.13} $$
# $$ \{\xi\} = \tfrac{1}{2} [Q]\{a\} \tag{3.14} $$
# $$ \{a\} = 2 [Q]^{-1}\{\xi\} \tag{3.15} $$
#
# With the two terms $i = 0, 1$ this is Rayleigh damping, $a_0 M + a_1 K$, fixed by the ratio
# at two modes; the thesis assumes 2 % (4.8 item 7). Between the anchor modes the ratio dips
# below 2 %, above them it grows with frequency as the thesis says ("damping ratios for higher
# modes are assumed to increase in proportion"). `grillage_lib.modal.modal_damping_ratios`:

# %%
from grillage_lib.bridge import Damping
from grillage_lib.modal import modal_damping_ratios, solve_modes

modes = solve_modes(model, 20)
f = modes.frequencies_hz
fig, ax = plt.subplots(figsize=(6, 3))
for dm, label in [(Damping("rayleigh", 0.02, (1, 2)), "Rayleigh, 2 % at modes 1, 2 (thesis 4.8)"),
                  (Damping("caughey", 0.02, (1, 2, 3)), "Caughey, 3 terms, 2 % at modes 1-3"),
                  (Damping("stiffness", 0.02, (1,)), "stiffness-proportional, 2 % at mode 1")]:
    ax.plot(f, 100 * modal_damping_ratios(dm, 2 * np.pi * f), "o-", ms=3, label=label)
ax.set(xlabel="natural frequency of the I-287 grillage (Hz)", ylabel="damping ratio (%)",
       ylim=(0, 8))
ax.legend(fontsize=8)
save_figure(fig, "fig_3_damping")

# %% [markdown]
# ### 3.1.7 Wheel loads to nodes (eqs. 3.24-3.30)
#
# A wheel load $P$ at distance $a$ from girder line 1 on a strip spanning $S$ between two
# lines is carried by the strip as a beam fixed at both lines (skew $\theta$):
#
# $$ P_{P1} = \frac{P (S-a)^2 (S+2a)}{S^3}, \quad T_{P1} = -\frac{P a (S-a)^2}{S^2},
#    \quad M_{P1} = -T_{P1} \tan\theta \tag{3.24} $$
# $$ P_{P2} = \frac{P a^2 (3S-2a)}{S^3}, \quad T_{P2} = \frac{P a^2 (S-a)}{S^2},
#    \quad M_{P2} = -T_{P2} \tan\theta \tag{3.25} $$
#
# and each reaction reaches the girder line's two nodes, a distance $\xi L$ and
# $(1-\xi) L$ away, by the girder's shape functions: cubic (Hermite) for the force and the
# bending moment, linear for the torque. With no skew, at the first node
#
# $$ P_1 = P_{P}\,(2\xi^3 - 3\xi^2 + 1), \quad M_1 = -P_{P}\, L (\xi - 2\xi^2 + \xi^3),
#    \quad T_1 = T_{P} (1-\xi) \tag{3.26} $$
#
# and at the second $P_2 = P_P (3\xi^2 - 2\xi^3)$, $M_2 = -P_P L (\xi^3 - \xi^2)$,
# $T_2 = T_P\,\xi$ (3.27; 3.28-3.30 the same on the second girder line); the skew terms add
# $M_P$ through the slopes of the same functions. The library writes all of it as one
# interpolation `grillage_lib.loads.point_operator` (numba kernel
# `grillage_lib.kernels.deck_point_operator`), whose transpose gives the deck's deflection
# under a wheel (3.32, 3.105). Below, the formulas are evaluated by hand for a wheel on the
# I-287 deck and compared with the library's nodal loads, and the loads' resultant is checked
# (force and both moments) for many random wheel positions. In the library's axes (z up, a
# downward load is negative and the bending rotation $r_y$ has the opposite sign of the
# thesis's $M$), the hand values below carry those signs.

# %%
from grillage_lib.loads import wheel_load_vector

sn, yl = g.s_m, g.y_m
x_w, y_w, P_w = 0.37 * bridge.span_m, 0.5 * (yl[4] + yl[5]) + 0.21, 16 * KIP
i = int(np.searchsorted(sn, x_w) - 1)
k = int(np.searchsorted(yl, y_w) - 1)
S, a = yl[k + 1] - yl[k], y_w - yl[k]
Lx, xi = sn[i + 1] - sn[i], (x_w - sn[i]) / (sn[i + 1] - sn[i])
PP = [P_w * (S - a) ** 2 * (S + 2 * a) / S**3, P_w * a**2 * (3 * S - 2 * a) / S**3]  # 3.24-3.25
TP = [-P_w * a * (S - a) ** 2 / S**2, P_w * a**2 * (S - a) / S**2]
hand = {}
for line, (pp, tp) in enumerate(zip(PP, TP)):
    for end, (nw, nm, nt) in enumerate([(2 * xi**3 - 3 * xi**2 + 1, Lx * (xi - 2 * xi**2 + xi**3), 1 - xi),
                                        (3 * xi**2 - 2 * xi**3, Lx * (xi**3 - xi**2), xi)]):
        node = g.node(i + end, k + line)
        hand[3 * node + 0] = -pp * nw        # vertical force (up positive)
        hand[3 * node + 1] = tp * nt         # torque about the girder (rx)
        hand[3 * node + 2] = pp * nm         # bending moment (ry)
f_lib = wheel_load_vector(g, [x_w], [y_w], P_w)
dofs = sorted(hand)
cmp = pd.DataFrame({"node": [d // 3 + 1 for d in dofs], "dof": [["w", "rx", "ry"][d % 3] for d in dofs],
                    "eqs 3.24-3.30 (kip, kip in)": [hand[d] / KIP / (1 if d % 3 == 0 else 1 / IN) for d in dofs],
                    "library": [f_lib[d] / KIP / (1 if d % 3 == 0 else 1 / IN) for d in dofs]})
others = np.delete(f_lib, dofs)
assert np.abs(others).max() == 0.0
err = max(abs(hand[d] - f_lib[d]) for d in dofs) / P_w
# resultants of random wheels: force and moments about both axes (statics)
rng = np.random.default_rng(3)
xs = rng.uniform(0, bridge.span_m, 200)
ys = rng.uniform(bridge.deck_left_y_m, bridge.deck_right_y_m, 200)
res_err = 0.0
for xr, yr in zip(xs, ys):
    fv = wheel_load_vector(g, [xr], [yr], 1.0)
    fz, mx, my = fv[0::3], fv[1::3], fv[2::3]
    X, Y = g.node_xy[:, 0], g.node_xy[:, 1]
    res_err = max(res_err, abs(fz.sum() + 1.0), abs((fz * Y).sum() + mx.sum() + yr) / bridge.span_m,
                  abs((fz * X).sum() - my.sum() + xr) / bridge.span_m)
save_table(pd.DataFrame({"check": ["eqs 3.24-3.30 by hand vs library (max |diff| / P)",
                                   "resultant force and moments, 200 random wheels (max rel.)"],
                         "value": [err, res_err], "tolerance": [1e-12, 1e-12]}),
           "table_3_wheel_load_checks")
display(Markdown(f"Largest difference, hand vs library: {err:.1e} of the wheel load; "
                 f"resultant error over 200 random wheels: {res_err:.1e}."))
cmp

# %% [markdown]
# ### 3.1.8-3.1.9 Equations of motion, displacements and strains
#
# $$ [M]\{\ddot\delta\} + [C]\{\dot\delta\} + [K]\{\delta\} = \{P\} \tag{3.30} $$
# $$ [K]\{\delta\} = \{P\} \tag{3.31} $$
#
# Between a girder's nodes the deflection follows the Hermite functions, and strain their
# curvature, at height $z$ from the neutral axis:
#
# $$ \upsilon = N_1 \upsilon_1 + N_2 \theta_1 + N_3 \upsilon_2 + N_4 \theta_2, \qquad
#    N_1 = 1 - 3\xi^2 + 2\xi^3,\ N_2 = L(\xi - 2\xi^2 + \xi^3),\ N_3 = 3\xi^2 - 2\xi^3,\
#    N_4 = L(\xi^3 - \xi^2) \tag{3.32} $$
# $$ \varepsilon = -z\left(N_1'' \upsilon_1 + N_2'' \theta_1 + N_3'' \upsilon_2 + N_4'' \theta_2\right),
#    \quad N_1'' = \frac{-6 + 12\xi}{L^2},\ N_2'' = \frac{-4 + 6\xi}{L},\
#    N_3'' = \frac{6 - 12\xi}{L^2},\ N_4'' = \frac{-2 + 6\xi}{L} \tag{3.33} $$
#
# (The extracted text has $N_3 = 3\xi^2 + 2\xi^3$ in 3.105 and $N_3'' = (-6+12\xi)/L^2$ in
# 3.33: sign slips; the functions above are the Hermite cubics.) The library's strain is the
# member's bending moment from its end forces, linear along the member, which is exact for
# the piecewise-constant shear between nodes (3.33's curvature is the same moment field for a
# member without load between its ends). A single simply supported beam tests 3.31-3.33: the
# midspan deflection under a midspan point load is $PL^3/48EI$ and the midspan strain
# $PL/4 \cdot c/EI$, exactly, for any mesh with a node at midspan.

# %%
from grillage_lib.elements import hermite
from grillage_lib.files.bridge_file import bridge_from_dict
from grillage_lib.response import GirderGauge, deflection, static_wheels

beam_doc = {"bridge": {"name": "beam", "span": "25 m"},
            "girders": [{"y": "0 m", "E": "29.43 GPa", "I": "2.9 m^4", "G": "11.3 GPa",
                         "J": "0.05 m^4", "mass": "2303 kg/m", "z_na": "0.75 m"}],
            "mesh": {"n_long": 8}, "damping": {"ratio": "0 %"}}
beam = assemble(bridge_from_dict(beam_doc))
Lb, EIb, Pb = 25.0, 29.43e9 * 2.9, 1.0e5
u = static_wheels(beam, [Lb / 2], [0.0], Pb)
w_mid = deflection(beam, u, [Lb / 2], [0.0])[0]
eps = GirderGauge(beam, 0, Lb / 2).strain(u, 0.0)
beam_checks = pd.DataFrame({
    "quantity": ["midspan deflection (mm)", "midspan bottom strain (microstrain)"],
    "grillage": [w_mid * 1000, eps * 1e6],
    "exact": [-Pb * Lb**3 / (48 * EIb) * 1000, Pb * Lb / 4 * 0.75 / EIb * 1e6]})
beam_checks["rel_error"] = beam_checks["grillage"] / beam_checks["exact"] - 1
save_table(beam_checks, "table_3_beam_static")
assert beam_checks["rel_error"].abs().max() < 1e-9

xi_ = np.linspace(0, 1, 101)
N = hermite(xi_, 1.0)
fig, ax = plt.subplots(figsize=(5.5, 2.8))
for j, lab in enumerate(["$N_1$", "$N_2 / L$", "$N_3$", "$N_4 / L$"]):
    ax.plot(xi_, N[:, j], label=lab)
ax.set(xlabel=r"$\xi = x / L$", ylabel="shape function", title="Hermite functions, eq. 3.32")
ax.legend(ncol=4, fontsize=8)
save_figure(fig, "fig_3_hermite")
beam_checks

# %% [markdown]
# ## 3.2 Road roughness
#
# A profile is a stationary Gaussian process, a sum of cosines with random phases
# $\theta_n$ uniform on $[0, 2\pi)$:
#
# $$ X(t) = \sum_{n=1}^{N} \alpha_n \cos(\omega_n t - \theta_n) \tag{3.35} $$
# $$ E[X^2] = \sum_n \tfrac{1}{2}\alpha_n^2 = \sigma^2 = 2\sum_n S_x(\omega_n)\Delta\omega
#    \ \Rightarrow\ \alpha_n = \sqrt{4 S_x(\omega_n)\Delta\omega} \tag{3.38-3.43} $$
#
# with a two-sided PSD of the white-noise-slope form (Dodds and Robson 1973)
#
# $$ S_x(\gamma) = \alpha\, \gamma^{-2} \tag{3.40} $$
#
# in the spatial frequency $\gamma = 1/\lambda$ (cycles/ft). In distance $\xi = Vt$:
#
# $$ X(\xi) = \sum_{n=1}^{N} \sqrt{4 S_x(\gamma_n)\Delta\gamma}\, \cos(2\pi\gamma_n \xi - \theta_n) \tag{3.45} $$
#
# The library (`grillage_lib.road.generate_profile`) uses the one-sided ISO 8608 PSD
# $G_d(n) = G_d(n_0)(n/n_0)^{-2}$, $G_d = 2S$, so its amplitudes $\sqrt{2 G_d \Delta n}$ are the
# same cosines; it draws one frequency at random inside each band, so the sum never repeats.
# The thesis does not say which roughness it used; ISO 8608 class A ("very good") is this
# notebook's default (`roughness`). Figure 3.5 (the thesis's own profile plot did not
# survive):

# %%
from scipy import signal

from grillage_lib.road import (ISO8608_CLASSES, class_of_gd, coherence_isotropic,
                               generate_profile, generate_two_tracks, iri, psd_iso8608)

dx = 0.05
length_m = road_length_ft * FT
x, z = generate_profile(length_m, dx, roughness, seed=seed)
fig, ax = plt.subplots(figsize=(9, 2.6))
ax.plot(x / FT, z / IN, lw=0.6)
ax.set(xlabel="distance (ft)", ylabel="elevation (in)",
       title=f"Figure 3.5: randomly generated road profile, ISO 8608 class {roughness}, seed {seed}")
save_figure(fig, "fig_3_5")

# %% [markdown]
# Its PSD estimated back from the profile (Welch's method, 8 segments) against the target,
# with the ISO 8608 class boundaries; and its International Roughness Index (Golden Car,
# `grillage_lib.road.iri`, thesis 3.2.3):

# %%
nper = int(len(z) // 8)
n_est, G_est = signal.welch(z, fs=1 / dx, nperseg=nper)          # one-sided, m^3
sel = (n_est >= 0.02) & (n_est <= 2.0)
gd0_fit = np.exp(np.mean(np.log(G_est[sel] * (n_est[sel] / 0.1) ** 2)))
nn = np.logspace(np.log10(0.01), np.log10(3), 200)
fig, ax = plt.subplots(figsize=(6, 3.6))
ax.loglog(n_est[1:], G_est[1:], lw=0.7, label="estimated from the profile")
ax.loglog(nn, psd_iso8608(nn, roughness), "k", lw=1.5, label=f"target, class {roughness}")
for c, (lo, mid, hi) in ISO8608_CLASSES.items():
    if c in "ABCD":
        ax.loglog(nn, psd_iso8608(nn, hi), ":", color="0.5", lw=0.7)
        ax.annotate(c, (0.012, psd_iso8608(0.012, mid)), fontsize=8, color="0.4")
ax.set(xlabel="spatial frequency n (cycles/m)", ylabel=r"$G_d(n)$ (m$^3$)", ylim=(1e-9, 1e-1))
ax.legend(fontsize=8)
save_figure(fig, "fig_3_psd")
road_tab = pd.DataFrame([{
    "roughness": roughness, "seed": seed, "length_ft": road_length_ft,
    "rms_in": z.std() / IN, "Gd_n0_target_m3": ISO8608_CLASSES[roughness][1],
    "Gd_n0_fitted_m3": gd0_fit, "class_of_fit": class_of_gd(gd0_fit),
    "IRI_m_km": iri(x, z)}])
save_table(road_tab, "table_3_road")
road_tab

# %% [markdown]
# ### 3.2.2 Two correlated tracks
#
# The right track $Y$ is built from the left $X$ and an independent $N$ of the same PSD so
# that the pair has the coherence of an isotropic surface for track spacing $b$:
#
# $$ Y(t) = \gamma_{xy}(\omega) X(t) + \sqrt{1 - \gamma_{xy}^2(\omega)}\, N(t) \tag{3.58} $$
# $$ \gamma_{xy}(\omega) = \frac{\int R(\rho)\, e^{-i\omega\xi} d\xi}{\int R(\xi)\, e^{-i\omega\xi} d\xi},
#    \qquad \rho = \sqrt{\xi^2 + b^2} \tag{3.59} $$
# $$ Y(t) = \sum_n \gamma(\omega_n)\sqrt{4S(\omega_n)\Delta\omega}\cos(\omega_n t - \phi_n)
#    + \sum_n \sqrt{1-\gamma^2(\omega_n)}\sqrt{4S(\omega_n)\Delta\omega}\cos(\omega_n t - \varphi_n) \tag{3.60} $$
#
# For the $n^{-2}$ PSD, 3.59 has the closed form $\gamma = \zeta K_1(\zeta)$,
# $\zeta = 2\pi n b$ (`grillage_lib.road.coherence_isotropic`). Below, two tracks 6 ft apart
# (the HS20 gauge), and the coherence estimated from them against the formula:

# %%
gauge = 6 * FT
x2, zl, zr = generate_two_tracks(length_m, dx, roughness, gauge, seed=seed)
n_c, coh = signal.coherence(zl, zr, fs=1 / dx, nperseg=nper // 2)
fig, axs = plt.subplots(1, 2, figsize=(10, 2.8), gridspec_kw={"width_ratios": [1.6, 1]})
view = x2 <= 100 * FT
axs[0].plot(x2[view] / FT, zl[view] / IN, lw=0.8, label="left track")
axs[0].plot(x2[view] / FT, zr[view] / IN, lw=0.8, label="right track")
axs[0].set(xlabel="distance (ft)", ylabel="elevation (in)", title="two tracks 6 ft apart (first 100 ft)")
axs[0].legend(fontsize=8)
axs[1].semilogx(n_c[1:], coh[1:], lw=0.8, label="estimated")
axs[1].semilogx(n_c[1:], coherence_isotropic(n_c[1:], gauge, squared=True), "k", label=r"$\gamma^2$, eq. 3.59")
axs[1].set(xlabel="n (cycles/m)", ylabel="coherence", xlim=(0.01, 3), ylim=(0, 1.05))
axs[1].legend(fontsize=8)
save_figure(fig, "fig_3_two_tracks")

# %% [markdown]
# ## 3.3 The vehicle
#
# The chapter-5 vehicle is the tractor-semitrailer of 3.3: tractor and semitrailer bodies
# (bounce, pitch, roll; tied at the fifth wheel), three tire-axle sets (bounce, roll), 11
# independent DOFs (eqs. 3.69-3.95), linear tires of 5,000 lb/in per tire, and multi-leaf
# springs with Fancher's hysteresis:
#
# $$ SF_i = SF_{env}(\delta_i) + \left(SF_{i-1} - SF_{env}(\delta_{i-1})\right)
#    e^{-|\delta_i - \delta_{i-1}|/\beta} \tag{3.61} $$
#
# where $SF_{env}$ is the upper envelope while the spring is loaded and the lower one while it
# unloads. Body inertias follow from a trapezoidal mass distribution (3.62-3.68;
# `grillage_lib.vehicles.body_inertias`). The shipped vehicle file's parameters and their
# sources are in the appendix. Its leaf-spring loops under cycles of growing amplitude
# (`grillage_lib.kernels.leaf_spring_force`; the thesis's Figures 3.8-3.10 references to
# measured loops are lost), and its natural frequencies:

# %%
from grillage_lib.files.vehicle_file import load_vehicle
from grillage_lib import leaf_spring_force
from grillage_lib.vehicles import natural_frequencies

vehicle = load_vehicle(ROOT / vehicle_file)
k_env, f_c, beta = 4000 * 4.448222 / IN / 2, 0.12 * 16 * KIP, 0.004    # one drive-axle spring
s = np.linspace(0, 6 * np.pi, 3000)
d = 0.01 * np.sin(s) * np.minimum(1, s / (2 * np.pi))                    # m, growing cycles
F = np.zeros_like(d)
for j in range(1, len(d)):
    F[j] = leaf_spring_force(F[j - 1], d[j - 1], d[j], k_env, f_c, beta)
fig, ax = plt.subplots(figsize=(4.8, 3.4))
ax.plot(d / IN, F / KIP, lw=1)
dd = np.array([d.min(), d.max()])
ax.plot(dd / IN, (k_env * dd + f_c) / KIP, "k--", lw=0.7)
ax.plot(dd / IN, (k_env * dd - f_c) / KIP, "k--", lw=0.7)
ax.set(xlabel="spring deflection from static (in)", ylabel="spring force increment (kip)",
       title="leaf spring, eq. 3.61 (envelopes dashed)")
save_figure(fig, "fig_3_leaf_spring")
vmodes = pd.DataFrame([{"mode": i + 1, "frequency_hz": m.frequency_hz, "dominant": m.label}
                       for i, m in enumerate(natural_frequencies(vehicle))])
save_table(vmodes, "table_3_vehicle_modes")
vmodes

# %% [markdown]
# ## 3.4 Time stepping and its verification
#
# The bridge (modal or full DOFs) and the vehicle are stepped together by Newmark's
# average-acceleration method, with an iteration per step on the wheel and leaf-spring forces
# (thesis 3.4.1, tolerance 0.01; the library uses 1e-6 relative):
#
# $$ \dot\delta_{t+\Delta t} = \dot\delta_t + \left[(1-\alpha)\ddot\delta_t + \alpha\ddot\delta_{t+\Delta t}\right]\Delta t \tag{3.103} $$
# $$ \delta_{t+\Delta t} = \delta_t + \dot\delta_t\Delta t + \left[\left(\tfrac12-\beta\right)\ddot\delta_t + \beta\ddot\delta_{t+\Delta t}\right]\Delta t^2 \tag{3.104} $$
#
# with $\alpha = 1/2$, $\beta = 1/4$ (the extracted 3.103 reads $(1+\alpha)$: a slip). Five
# checks follow: an exact solution, an independent solver, an independent code, and the mesh
# and the time step refined.
#
# ### Moving force on a beam: exact solution (Fryba 1999)
#
# A constant force $P$ crossing a simply supported undamped beam at speed $v$ has the modal
# series solution (Fryba 1999, eq. 1.30), with $\omega_j = (j\pi/L)^2\sqrt{EI/m}$ and
# $\Omega_j = j\pi v/L$:
#
# $$ w(L/2, t) = \sum_j \frac{2P}{mL(\omega_j^2 - \Omega_j^2)}
#    \left(\sin\Omega_j t - \frac{\Omega_j}{\omega_j}\sin\omega_j t\right)\sin\frac{j\pi}{2} $$
#
# (then free vibration). The beam is the interfaces page's (Yang and Yau 1997: $L$ = 25 m,
# $EI$ = 29.43 GPa x 2.9 m$^4$, $m$ = 2303 kg/m), the speed parameter
# $\alpha = v/(2 f_1 L)$.

# %%
from grillage_lib.dynamics import simulate
from grillage_lib.vehicles import Vehicle

mb = 2303.0
F1 = np.pi / (2 * Lb**2) * np.sqrt(EIb / mb)


def fryba_midspan(t, v, n_terms=80):
    w = np.zeros_like(t)
    te = Lb / v
    for j in range(1, n_terms + 1):
        om, Om = (j * np.pi / Lb) ** 2 * np.sqrt(EIb / mb), j * np.pi * v / Lb
        A = 2 * Pb / (mb * Lb) / (om**2 - Om**2)
        q = A * (np.sin(Om * t) - Om / om * np.sin(om * t))
        qe = A * (np.sin(Om * te) - Om / om * np.sin(om * te))
        qde = A * Om * (np.cos(Om * te) - np.cos(om * te))
        qa = qe * np.cos(om * (t - te)) + qde / om * np.sin(om * (t - te))
        w += np.where(t < 0, 0, np.where(t <= te, q, qa)) * np.sin(j * np.pi / 2)
    return -w


beam28 = assemble(bridge_from_dict({**beam_doc, "mesh": {"n_long": 28}}))
force = Vehicle("force", "moving_force", np.array([0.0]), np.array([0.0]), np.array([Pb]))
rows = []
fig, ax = plt.subplots(figsize=(7, 3.2))
for alpha in fryba_alphas:
    v = alpha * 2 * F1 * Lb
    for method in ("modal", "full"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = simulate(beam28, force, v, dt_s=min(1e-3, Lb / v / 800), method=method,
                         approach_m=0.0, free_vibration_s=0.1, cutoff_hz=2000.0)
        exact = fryba_midspan(r.time_s, v)
        rows.append({"alpha": alpha, "speed_m_s": v, "method": method,
                     "peak_exact_mm": np.abs(exact).max() * 1000,
                     "peak_ours_mm": np.abs(r.disp["mid_g1"]).max() * 1000,
                     "max_diff_over_peak": np.abs(r.disp["mid_g1"] - exact).max() / np.abs(exact).max()})
        if method == "modal":
            ax.plot(r.time_s * v / Lb, r.disp["mid_g1"] * 1000, lw=1.2, label=f"ours, alpha = {alpha}")
            ax.plot(r.time_s * v / Lb, exact * 1000, "k:", lw=1)
ax.set(xlabel="force position x / L", ylabel="midspan deflection (mm)",
       title="moving force: grillage (solid) vs Fryba's series (dotted)")
ax.legend(fontsize=8)
save_figure(fig, "fig_3_fryba")
fryba = save_table(pd.DataFrame(rows), "table_3_fryba")
assert fryba["max_diff_over_peak"].max() < 5e-3
fryba

# %% [markdown]
# ### Sprung mass against an independent ODE solution
#
# A body of mass $m_v$ on a spring $k_v$ riding the same beam, with the beam as its analytic
# modes, integrated by SciPy's DOP853 at a relative tolerance of 1e-11 (nothing shared with
# the library but the problem): $\ddot q_j + \omega_j^2 q_j = -\phi_j(vt)F$,
# $m_v\ddot z = F - m_v g$, $F = m_v g + k_v(w(vt) - z)$. Two cases: a 10 Hz body with a
# tenth of the span's mass, and Yang and Yau's (1997) 5750 kg on 1595 kN/m.

# %%
from scipy.integrate import solve_ivp


def sprung_reference(mv, kv, v, t_end, n_modes=12):
    j = np.arange(1, n_modes + 1)
    om = (j * np.pi / Lb) ** 2 * np.sqrt(EIb / mb)
    c = np.sqrt(2 / (mb * Lb))

    def rhs(t, s_):
        q, qd, zz, zd = s_[:n_modes], s_[n_modes:2 * n_modes], s_[-2], s_[-1]
        xx = v * t
        phi = c * np.sin(j * np.pi * xx / Lb) if 0 <= xx <= Lb else np.zeros(n_modes)
        dF = kv * (phi @ q - zz)
        return np.concatenate([qd, -om**2 * q - phi * (mv * 9.80665 + dF), [zd, dF / mv]])

    t = np.arange(0, t_end, 1e-4)
    sol = solve_ivp(rhs, (0, t_end), np.zeros(2 * n_modes + 2), t_eval=t, method="DOP853",
                    rtol=1e-11, atol=1e-14, max_step=2e-3)
    return t, (c * np.sin(j * np.pi / 2)) @ sol.y[:n_modes]


def sprung_vehicle(mv, kv):
    return Vehicle("sprung", "sprung_mass", np.array([0.0]), np.array([0.0]),
                   np.array([mv * 9.80665]), M=np.array([[mv]]), K=np.zeros((1, 1)),
                   C=np.zeros((1, 1)), tire_B=np.array([[1.0]]), tire_k=np.array([kv]),
                   tire_c=np.array([0.0]), body_z_B=np.array([[1.0]]), body_names=("body",))


v = 100 / 3.6
rows = []
fig, ax = plt.subplots(figsize=(7, 3))
sprung_cases = [("10 Hz body, 0.1 span mass", 0.1 * mb * Lb, 0.1 * mb * Lb * (2 * np.pi * 10) ** 2),
                ("Yang and Yau 1997", 5750.0, 1595e3)]
for label, mv, kv in (sprung_cases[1:] if quick else sprung_cases):
    tr, wr = sprung_reference(mv, kv, v, Lb / v)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate(beam28, sprung_vehicle(mv, kv), v, dt_s=1e-4, approach_m=0.0,
                     free_vibration_s=0.0, cutoff_hz=2500.0)
    sel = r.time_s <= Lb / v
    w = np.interp(tr, r.time_s[sel], r.disp["mid_g1"][sel])
    rows.append({"case": label, "peak_reference_mm": np.abs(wr).max() * 1000,
                 "peak_ours_mm": np.abs(w).max() * 1000,
                 "max_diff_over_peak": np.abs(w - wr).max() / np.abs(wr).max()})
    ax.plot(tr * v / Lb, w * 1000, lw=1.2, label=f"ours: {label}")
    ax.plot(tr * v / Lb, wr * 1000, "k:", lw=1)
ax.set(xlabel="vehicle position x / L", ylabel="midspan deflection (mm)",
       title="sprung mass: grillage (solid) vs DOP853 on analytic modes (dotted)")
ax.legend(fontsize=8)
save_figure(fig, "fig_3_sprung_mass")
sprung = save_table(pd.DataFrame(rows), "table_3_sprung_mass")
assert sprung["max_diff_over_peak"].max() < 0.01
sprung

# %% [markdown]
# ### Long, flexible spans: the modes left out
#
# The default modal path keeps the modes below three times the highest frequency the outputs
# resolve (48 Hz). A long, flexible span keeps very few (a 2 Hz beam line keeps 4), and the
# rest of the bridge's flexibility under the wheel belongs to the modes left out. They respond
# quasi-statically, and the library keeps them in two places (the mode-acceleration method,
# Craig and Kurdila 2006):
#
# * in the **outputs**, $\Delta u = O\,(K^{-1} - \Phi\Omega^{-2}\Phi^T)\,f(t)$ from the wheel
#   loads (the static correction);
# * in the **coupling**: the wheel-to-wheel flexibility of the modes left out,
#
# $$ F_r(x) = L(x)\,\left(K^{-1} - \Phi\Omega^{-2}\Phi^T\right) L(x)^T , $$
#
# with $L(x)$ the wheels' deck operators (eq. 3.105) with the front axle at $x$, joins the
# bridge's block of the per-step wheel-force solve: the contact points move by
# $-F_r G$ besides $\Phi q$, in series with the tires (algebraic with rigid contact).
# $K^{-1}$ is needed only on the DOFs the wheels touch (one forward sweep of the band factor,
# once per model and path). $F_r$ is exact at every step: within an element each wheel's
# operator is a cubic in its position, so a pair of wheels sees a $4 \times 4$ form per pair
# of elements, formed when a wheel enters an element. (Interpolating $F_r$ between sampled
# positions is not enough on a grillage: the torsional rotation's linear shape along a girder
# puts a kink in $F_r$ at every node; on the five-girder grid at 20 Hz the body acceleration
# was 1.5 % of its peak off the independent reference with four samples per element.) The two
# do not overlap: the coupling term changes the wheel forces only, and the output correction
# maps those forces to the outputs.
#
# Why not simply keep more modes: the flexibility a wheel feels locally is spread over very
# high modes (on a beam the modes' share falls only as $1/j^4$), and a short wheelbase on a
# long span needs them all, while the residual is exact for any number of modes kept and costs
# no more time steps.
#
# A floor on the number of modes answers a different shortfall, on short, stiff decks. A
# grillage of $n$ girder lines has its modes in families of $n$ (one per transverse shape of
# the lines' deflections) for each number of longitudinal half-waves, and the first family
# carries nearly all of a wheel's deflection. When its top lies above the cut-off (the
# five-girder deck of `benchmarks/modal_accuracy.py` at 30 Hz: modes at 30.0, 30.3, 32.1,
# 38.7 and 52.1 Hz against the 48 Hz cut-off), both corrections hold that mode's static
# share, but not the free vibration each wheel sets going in it as it rolls onto the span
# (about $v\,(\pi/L)/\omega$ of its static share, undamped): 0.29 % of the midspan peak at
# 30 m/s, 0.017 % with the mode kept. So the modal path keeps at least one mode per girder
# line (`grillage_lib.dynamics.modal_floor`).
#
# The check: the sprung mass of the previous section (body 2 Hz on its spring, rigid contact)
# crossing beam lines of the same section whose span gives each first frequency
# ($f_1 = \pi/(2L^2)\sqrt{EI/m}$), at 30 m/s, against the independent ODE on 20 analytic
# modes (`grillage_lib.reference.sprung_mass_on_beam`, DOP853; the modes above the 20th are
# 0.03 % of the body acceleration); the engine on its default modal path with and without
# the residual flexibility.
# The error is the largest difference of the body acceleration over the crossing relative to
# its peak. `benchmarks/modal_accuracy.py` runs the full grid (two speeds, a five-girder deck
# with the vehicle off-centre, deflections and wheel forces too).

# %%
from grillage_lib.reference import sprung_mass_on_beam

rows = []
for f1 in residual_f1_hz:
    L_f = float(np.sqrt(np.pi / (2 * f1) * np.sqrt(EIb / mb)))
    beam_f = assemble(bridge_from_dict({**beam_doc, "bridge": {"name": "beam", "span": f"{L_f} m"},
                                        "mesh": {"n_long": 40}, "damping": {"ratio": "0 %"}}))
    for ratio in residual_mass_ratios:
        mv = ratio * mb * L_f
        kv = mv * (2 * np.pi * 2.0) ** 2
        v = 30.0
        n_ref = 20
        om_ref = (np.arange(1, n_ref + 1) * np.pi / L_f) ** 2 * np.sqrt(EIb / mb)
        atol = np.concatenate([np.full(n_ref, 1e-9), 1e-9 * om_ref, [1e-9, 1e-7]])
        tr, wr, ar = sprung_mass_on_beam(L_f, EIb, mb, v, mv, kv, n_modes=n_ref, rtol=1e-6,
                                         atol=atol, dt_out=5e-4)
        for on in (True, False):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = simulate(beam_f, sprung_vehicle(mv, kv), v, dt_s=min(1e-4, 1e-3 / f1),
                             approach_m=0.0, free_vibration_s=0.0, residual_flexibility=on)
            sel = r.time_s <= L_f / v
            a = np.interp(tr, r.time_s[sel], r.body_a_m_s2[sel, 0])
            w = np.interp(tr, r.time_s[sel], r.disp["mid_g1"][sel])
            rows.append({"f1_hz": f1, "span_m": L_f, "mass_ratio": ratio,
                         "residual_flexibility": on, "modes_kept": r.n_modes,
                         "body_acc_error": np.abs(a - ar).max() / np.abs(ar).max(),
                         "midspan_error": np.abs(w - wr).max() / np.abs(wr).max()})
resid = save_table(pd.DataFrame(rows), "table_3_residual_flexibility")
fig, ax = plt.subplots(figsize=(6, 3.4))
for k, ratio in enumerate(residual_mass_ratios):
    for on, style in ((True, "o-"), (False, "s--")):
        sub = resid[(resid["mass_ratio"] == ratio) & (resid["residual_flexibility"] == on)]
        ax.semilogy(sub["f1_hz"], 100 * sub["body_acc_error"], style, color=f"C{k}", ms=4,
                    label=f"m/M = {ratio:g}, " + ("with" if on else "without") + " residual")
ax.axhline(0.3, color="0.4", lw=0.8, ls=":")
ax.set(xlabel="first frequency of the beam line (Hz)", ylabel="body acceleration error (% of peak)",
       title="modal path (48 Hz cut-off) vs independent ODE, 30 m/s")
ax.legend(fontsize=6, ncol=2, loc="center right")
save_figure(fig, "fig_3_residual_flexibility")
assert resid[resid["residual_flexibility"]]["body_acc_error"].max() < 3e-3
resid

# %% [markdown]
# ### The same grillage in OpenSees
#
# `grillage_lib.opensees_export` builds the identical grillage in OpenSeesPy (an independent
# code: its own elements, assembly, eigen solver and Newmark), with lumped masses. Compared:
# the first six frequencies, the static deflections under an HS20 at midspan, and the
# midspan deflection histories under the HS20's wheel loads moving at `speed_mph`, both
# codes given the same nodal load history (Rayleigh 2 % at modes 1 and 2, $\Delta t$ = 1 ms).

# %%
import scipy.sparse as sp

from grillage_lib.dynamics import Output
from grillage_lib.loads import point_operator
from grillage_lib.modal import rayleigh_coefficients
from grillage_lib.opensees_export import (opensees_frequencies, opensees_moving_loads,
                                          opensees_static)
from grillage_lib.response import static_solve

hs20 = load_vehicle(ROOT / "data/vehicles/hs20.toml")
lumped = bridge.replace(mass_model="lumped")
mod_l = assemble(lumped)
gl_ = mod_l.grid
f_ours = solve_modes(mod_l, 6).frequencies_hz
with quiet_native_output():
    f_os = opensees_frequencies(lumped, 6)
# static: HS20 with its middle axle at midspan, centred on the deck
X0 = bridge.span_m / 2 + hs20.wheel_x_m[2]
fstat = wheel_load_vector(gl_, X0 - hs20.wheel_x_m, bridge.centre_y_m + hs20.wheel_y_m,
                          hs20.wheel_static_n)
u_ours = static_solve(mod_l, fstat)
with quiet_native_output():
    u_os = opensees_static(lumped, fstat)
i_mid = int(np.argmin(np.abs(gl_.s_m - bridge.span_m / 2)))
mid_nodes = [gl_.node(i_mid, kk) for kk in range(gl_.n_girders)]
w_static_ours = u_ours[3 * np.array(mid_nodes)]
w_static_os = u_os[3 * np.array(mid_nodes)]
# transient: the same nodal load history in both
om = solve_modes(mod_l, 2).omega
a0, a1 = rayleigh_coefficients(om[0], om[1], 0.02, 0.02)
rows_ = np.zeros((len(mid_nodes), mod_l.n_free))
dd_, cc_ = point_operator(gl_, gl_.node_xy[mid_nodes, 0], gl_.node_xy[mid_nodes, 1])
for rr in range(len(mid_nodes)):
    ok = mod_l.full_to_free[dd_[rr]] >= 0
    np.add.at(rows_[rr], mod_l.full_to_free[dd_[rr]][ok], cc_[rr][ok])
out = Output([f"node{n + 1}" for n in mid_nodes], ["w"] * len(mid_nodes), sp.csr_matrix(rows_))
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    rt = simulate(mod_l, hs20, speed_mph * MPH, dt_s=1e-3, approach_m=1.0, free_vibration_s=0.5,
                  outputs=out, method="full")
Xw = rt.front_axle_x_m[:, None] - hs20.wheel_x_m[None, :]
loads = np.array([wheel_load_vector(gl_, Xw[n], bridge.centre_y_m + hs20.wheel_y_m,
                                    hs20.wheel_static_n) for n in range(len(Xw))])
with quiet_native_output():
    w_os_t, _ = opensees_moving_loads(lumped, loads, 1e-3, mid_nodes, rayleigh=(a0, a1))
w_ours_t = np.column_stack([rt.disp[nm] for nm in out.names])
os_tab = pd.DataFrame(
    [{"quantity": f"frequency mode {j + 1} (Hz)", "ours": f_ours[j], "opensees": f_os[j]} for j in range(6)]
    + [{"quantity": f"static midspan deflection {bridge.girders[kk].name} (in)",
        "ours": w_static_ours[kk] / IN, "opensees": w_static_os[kk] / IN} for kk in range(len(mid_nodes))]
    + [{"quantity": "moving HS20: peak midspan deflection, any girder (in)",
        "ours": -np.abs(w_ours_t).max() / IN, "opensees": -np.abs(w_os_t).max() / IN},
       ])
os_tab["rel_diff"] = os_tab["ours"] / os_tab["opensees"] - 1
hist_diff = np.abs(w_ours_t - w_os_t).max() / np.abs(w_os_t).max()
os_tab.loc[len(os_tab)] = {"quantity": "moving HS20: max |difference| of the histories / peak",
                           "ours": np.nan, "opensees": np.nan, "rel_diff": hist_diff}
save_table(os_tab, "table_3_opensees")
assert os_tab["rel_diff"].abs().max() < 1e-6
fig, ax = plt.subplots(figsize=(7, 3))
for kk in (0, len(mid_nodes) // 2, len(mid_nodes) - 1):
    ax.plot(rt.time_s, w_ours_t[:, kk] / IN, lw=1.2, label=f"ours {bridge.girders[kk].name}")
    ax.plot(rt.time_s, w_os_t[:, kk] / IN, "k:", lw=1)
ax.set(xlabel="time (s)", ylabel="midspan deflection (in)",
       title=f"HS20 wheel loads at {speed_mph:g} mph over I-287: ours (solid), OpenSees (dotted)")
ax.legend(fontsize=8)
save_figure(fig, "fig_3_opensees")
os_tab

# %% [markdown]
# ### Mesh convergence
#
# The I-287 grillage with equal elements, `mesh_n_long` per girder line, the thesis's own
# uneven 28-element mesh (4.7) for reference: the first three frequencies, the static midspan
# deflection of the most loaded girder under the HS20 at midspan, and the peak midspan
# deflection and acceleration under the HS20 moving at `speed_mph` on a smooth road. The
# `_change` columns are the relative change from the next coarser mesh. Frequencies and
# deflections settle to four digits by 16 elements; the peak acceleration, which carries
# every mode up to the 60 Hz cut-off (their number grows with the mesh) and the kinks of the
# load history where wheels cross nodes, moves by about 1 % between meshes.

# %%
def study(b):
    mdl = assemble(b)
    fr = solve_modes(mdl, 3).frequencies_hz
    gg = mdl.grid
    us = static_solve(mdl, wheel_load_vector(gg, X0 - hs20.wheel_x_m,
                                             b.centre_y_m + hs20.wheel_y_m, hs20.wheel_static_n))
    xm = np.full(b.n_girders, b.span_m / 2)
    w_st = deflection(mdl, us, xm, b.girder_y_m).min()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rr = simulate(mdl, hs20, speed_mph * MPH, dt_s=5e-4, free_vibration_s=0.5, cutoff_hz=60.0)
    wd = min(rr.disp[f"mid_g{kk + 1}"].min() for kk in range(b.n_girders))
    ad = max(np.abs(rr.acc[f"mid_g{kk + 1}"]).max() for kk in range(b.n_girders))
    return {"f1_hz": fr[0], "f2_hz": fr[1], "f3_hz": fr[2], "static_w_in": w_st / IN,
            "peak_w_in": wd / IN, "peak_a_in_s2": ad / IN}


rows = [{"mesh": f"{n} equal", "n_long": n, **study(bridge.replace(x_nodes_m=np.linspace(0, bridge.span_m, n + 1)))}
        for n in mesh_n_long]
rows.append({"mesh": "thesis 4.7 (28 uneven)", "n_long": len(bridge.x_nodes_m) - 1, **study(bridge)})
mesh = pd.DataFrame(rows)
for col in ["f1_hz", "static_w_in", "peak_a_in_s2"]:
    mesh[f"{col}_change"] = mesh[col].diff() / mesh[col].shift()
mesh.loc[mesh.index[-1], [c for c in mesh if c.endswith("_change")]] = np.nan
save_table(mesh, "table_3_mesh")
eq = mesh.iloc[:-1]
fig, axs = plt.subplots(1, 3, figsize=(10, 2.8))
for ax, col, lab in zip(axs, ["f1_hz", "static_w_in", "peak_a_in_s2"],
                        ["first frequency (Hz)", "static midspan deflection (in)", "peak midspan accel. (in/s$^2$)"]):
    ax.semilogx(eq["n_long"], eq[col], "o-")
    ax.axhline(mesh[col].iloc[-1], color="k", ls=":", lw=0.8, label="thesis mesh")
    ax.set(xlabel="elements per girder line", title=lab)
axs[0].legend(fontsize=8)
fig.tight_layout()
save_figure(fig, "fig_3_mesh")
mesh

# %% [markdown]
# ### Time-step convergence
#
# The coupled run that chapter 5 repeats (a vehicle at `speed_mph` on the class-`roughness`
# road over I-287, the same profile for every run) at each of `time_steps_s`, with the modes kept fixed (cut-off 40 Hz) so
# that only the time step changes. The error of a run is the largest difference of its
# midspan deflection and acceleration histories (girder of the largest response) from a
# reference run at half the smallest step, at the instants all runs share, relative to the
# reference's peak. Two vehicles: the HS20 as linear quarter-cars (`hs20_sprung.toml`) and
# the tractor-semitrailer, whose leaf springs (3.61) switch between their loading and
# unloading branches during the run. Newmark's average-acceleration method is second order:
# halving $\Delta t$ should divide the error by about four; both runs show it (the springs'
# switching does not spoil it at these steps). The
# thesis's 1 ms is inside its own rule $\Delta t < 1/(20 f)$ for the 16 Hz the outputs
# resolve.

# %%
from grillage_lib.road import road_for_run

# one road for every run: simulate(road="A") would draw a profile for each run's own x-range,
# and that range (so the random draw) changes with the time step
road = road_for_run(roughness, seed=seed, x_min_m=-100 * IN - vehicle.wheel_x_m.max() - 2,
                    x_max_m=bridge.span_m + vehicle.wheel_x_m.max() + 1.5 * speed_mph * MPH + 5,
                    track_spacing_m=gauge)


# the run starts a whole number of steps before t = 0: an approach that is a multiple of every
# step makes the start (and so the vehicle's initial state on the road) the same in all runs
v_run = speed_mph * MPH
approach = v_run * max(time_steps_s) * np.ceil(100 * IN / (v_run * max(time_steps_s)))


def vehicle_run(veh, dt, cutoff=40.0, mdl=model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(mdl, veh, v_run, road=road, dt_s=dt, cutoff_hz=cutoff, approach_m=approach)


rows = []
fig, ax = plt.subplots(figsize=(5.5, 3.2))
for vname, veh in [("HS20 quarter-cars (linear)", load_vehicle(ROOT / "data/vehicles/hs20_sprung.toml")),
                   ("tractor-semitrailer (leaf springs)", vehicle)]:
    fine = vehicle_run(veh, min(time_steps_s) / 2)
    gmax = int(np.argmin([fine.disp[f"mid_g{kk + 1}"].min() for kk in range(bridge.n_girders)]))
    key = f"mid_g{gmax + 1}"
    t_common = np.arange(0.0, fine.time_s[-1] - 0.05, max(time_steps_s))
    ref_w = np.interp(t_common, fine.time_s, fine.disp[key])
    ref_a = np.interp(t_common, fine.time_s, fine.acc[key])
    sub = []
    for dt in sorted(time_steps_s, reverse=True):
        r = vehicle_run(veh, dt)
        sub.append({"vehicle": vname, "dt_s": dt,
                    "deflection_error": np.abs(np.interp(t_common, r.time_s, r.disp[key]) - ref_w).max() / np.abs(ref_w).max(),
                    "acceleration_error": np.abs(np.interp(t_common, r.time_s, r.acc[key]) - ref_a).max() / np.abs(ref_a).max(),
                    "peak_w_in": r.disp[key].min() / IN, "peak_a_in_s2": np.abs(r.acc[key]).max() / IN})
    sub = pd.DataFrame(sub)
    sub["deflection_error_ratio"] = sub["deflection_error"].shift() / sub["deflection_error"]
    sub["acceleration_error_ratio"] = sub["acceleration_error"].shift() / sub["acceleration_error"]
    rows.append(sub)
    ax.loglog(sub["dt_s"], sub["acceleration_error"], "o-", label=f"acceleration, {vname}")
    ax.loglog(sub["dt_s"], sub["deflection_error"], "s--", ms=4, label=f"deflection, {vname}")
ts = pd.concat(rows, ignore_index=True)
ref = np.array([min(time_steps_s), max(time_steps_s)])
ax.loglog(ref, 0.3 * (ref / ref.max()) ** 2, "k-", lw=0.6, label=r"$\propto \Delta t^2$")
ax.loglog(ref, 0.3 * (ref / ref.max()), "k:", lw=0.6, label=r"$\propto \Delta t$")
ax.set(xlabel=r"$\Delta t$ (s)", ylabel="error of the history (of its peak)")
ax.legend(fontsize=7)
save_figure(fig, "fig_3_timestep")
save_table(ts, "table_3_timestep")
ts


def tractor_run(dt, cutoff=40.0):
    return vehicle_run(vehicle, dt, cutoff)

# %% [markdown]
# ### The tractor-semitrailer over I-287
#
# The chapter-5 vehicle at `speed_mph` on the class-`roughness` road over the I-287 bridge,
# with the thesis's 1 ms step, 100 in of approach (thesis 4.8 item 1) and 1 s of free
# vibration after the rear axle leaves: the midspan deflection and acceleration of every
# girder, the wheel forces, and the bodies' accelerations.

# %%
r = tractor_run(dt_s, cutoff=None)
t = r.time_s
fig, axs = plt.subplots(2, 2, figsize=(11, 5.6), sharex=True)
for kk, gl in enumerate(bridge.girders):
    axs[0, 0].plot(t, r.disp[f"mid_g{kk + 1}"] / IN, lw=0.8, label=gl.name)
    axs[1, 0].plot(t, r.acc[f"mid_g{kk + 1}"] / IN, lw=0.6)
axs[0, 0].set(ylabel="midspan deflection (in)")
axs[0, 0].legend(fontsize=7, ncol=3)
axs[1, 0].set(xlabel="time (s)", ylabel="midspan acceleration (in/s$^2$)")
wf = r.wheel_force_n / KIP
for j in range(wf.shape[1]):
    axs[0, 1].plot(t, wf[:, j], lw=0.7)
axs[0, 1].set(ylabel="wheel forces (kip)")
for j in range(r.body_a_m_s2.shape[1]):
    axs[1, 1].plot(t, r.body_a_m_s2[:, j] / IN, lw=0.7, label=vehicle.body_names[j] if j < len(vehicle.body_names) else f"body {j + 1}")
axs[1, 1].set(xlabel="time (s)", ylabel="body acceleration (in/s$^2$)")
axs[1, 1].legend(fontsize=7)
fig.suptitle(f"{vehicle.name} at {speed_mph:g} mph, ISO 8608 class {roughness} (seed {seed}), over {bridge.name}")
fig.tight_layout()
save_figure(fig, "fig_3_tractor")
static = wf[0].sum()
tractor = pd.DataFrame([{
    "speed_mph": speed_mph, "roughness": roughness, "seed": seed, "dt_s": dt_s,
    "peak_deflection_in": min(r.disp[f"mid_g{kk + 1}"].min() for kk in range(bridge.n_girders)) / IN,
    "peak_abs_accel_in_s2": max(np.abs(r.acc[f"mid_g{kk + 1}"]).max() for kk in range(bridge.n_girders)) / IN,
    "peak_strain_ue": max(r.disp[f"strain_mid_g{kk + 1}"].max() for kk in range(bridge.n_girders)) * 1e6,
    "wheel_force_max_over_static": (wf / wf[0]).max(), "lost_contact": bool(r.lost_contact),
    "modes_kept": r.n_modes, "mean_iterations": r.iterations[1:].mean(), "wall_s": r.wall_s}])
save_table(tractor.drop(columns="wall_s"), "table_3_tractor")
tractor

# %%
display(Markdown(f"Chapter 3 ran in {time.perf_counter() - t_start:.1f} s."))
