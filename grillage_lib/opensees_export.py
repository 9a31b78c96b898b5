"""Export a grillage as an OpenSeesPy script that builds the identical model.

The script defines a 3-D model (ndm 3, ndf 6) with the grillage in the x-y plane, z up:

* every node restrained in ux, uy and rz (the grillage's in-plane DOFs), supports also in uz
  and rx (the explicit form's support conditions), bending rotation ry free or on a zeroLength rotational spring;
* one ``elasticBeamColumn`` per member with the member's flexural and torsional rigidities
  given as ``E = EI, Iy = 1`` and ``G = GJ, J = 1`` (bending about the local y axis, which is
  horizontal since ``vecxz = (0, 0, 1)``), A = 1 (axial DOFs are restrained anyway);
* nodal masses equal to the diagonal of the model's **lumped** mass matrix (thesis eq. 3.10),
  so that both codes use the same mass matrix: compare with the model assembled with
  ``mass="lumped"``.

It leaves the model in the OpenSees domain and runs no analysis.
"""
from __future__ import annotations

import numpy as np

from .assembly import assemble
from .bridge import Bridge
from .elements import RX, RY, W


def opensees_script(bridge: Bridge) -> str:
    """The text of an OpenSeesPy script building ``bridge``'s grillage (see module doc)."""
    if bridge.form != "plane":
        raise ValueError(f"{bridge.name}: the OpenSees export writes the plane form only "
                         f"(mesh.form = 'plane'), not {bridge.form!r}")
    model = assemble(bridge, mass="lumped")
    grid = model.grid
    Md = model.M_full.diagonal()
    fixed = set(model.fixed.tolist())
    lines = [
        f"# OpenSeesPy model of the grillage '{bridge.name}', exported by grillage_lib.",
        "# Units: N, m, kg, s. Nodes are numbered from 1 (grillage node i -> tag i + 1).",
        "import openseespy.opensees as ops",
        "",
        "ops.wipe()",
        "ops.model('basic', '-ndm', 3, '-ndf', 6)",
        "",
        "# nodes: (tag, x, y, z)",
    ]
    for n, (x, y) in enumerate(grid.node_xy):
        lines.append(f"ops.node({n + 1}, {float(x)!r}, {float(y)!r}, 0.0)")
    lines += ["", "# restraints: ux uy uz rx ry rz (1 = fixed)"]
    for n in range(grid.n_nodes):
        uz = 1 if 3 * n + W in fixed else 0
        rx = 1 if 3 * n + RX in fixed else 0
        lines.append(f"ops.fix({n + 1}, 1, 1, {uz}, {rx}, 0, 1)")
    lines += ["", "# lumped masses (kg, kg m^2) on uz, rx, ry"]
    for n in range(grid.n_nodes):
        mw, mrx, mry = (float(Md[3 * n + d]) for d in (W, RX, RY))
        if mw or mrx or mry:
            lines.append(f"ops.mass({n + 1}, 0.0, 0.0, {mw!r}, {mrx!r}, {mry!r}, 0.0)")
    lines += ["", "ops.geomTransf('Linear', 1, 0.0, 0.0, 1.0)",
              "# members: elasticBeamColumn(tag, i, j, A, E=EI, G=GJ, J=1, Iy=1, Iz=1, transf)"]
    for e, (i, j) in enumerate(grid.mem_nodes.tolist()):
        lines.append(f"ops.element('elasticBeamColumn', {e + 1}, {i + 1}, {j + 1}, 1.0, "
                     f"{float(grid.mem_EI[e])!r}, {float(grid.mem_GJ[e])!r}, 1.0, 1.0, 1.0, 1)")
    k_rot = bridge.bearing_rot_stiffness_nm_rad
    if k_rot > 0:
        lines += ["", f"# bearing rotational springs about y: {k_rot!r} N m/rad at every girder end",
                  f"ops.uniaxialMaterial('Elastic', 1, {float(k_rot)!r})"]
        ng, ns = grid.n_girders, grid.n_sections
        ends = list(range(ng)) + [(ns - 1) * ng + k for k in range(ng)]
        tag_node = grid.n_nodes + 1
        tag_elem = len(grid.mem_nodes) + 1
        for n in ends:
            x, y = grid.node_xy[n]
            lines.append(f"ops.node({tag_node}, {float(x)!r}, {float(y)!r}, 0.0)")
            lines.append(f"ops.fix({tag_node}, 1, 1, 1, 1, 1, 1)")
            lines.append(f"ops.element('zeroLength', {tag_elem}, {tag_node}, {n + 1}, "
                         "'-mat', 1, '-dir', 5)")
            tag_node += 1
            tag_elem += 1
    lines.append("")
    return "\n".join(lines)


def _build_in_opensees(bridge: Bridge):
    import openseespy.opensees as ops

    exec(compile(opensees_script(bridge), f"<opensees {bridge.name}>", "exec"), {})
    return ops


def opensees_frequencies(bridge: Bridge, n: int = 6) -> np.ndarray:
    """The ``n`` lowest natural frequencies (Hz) computed by OpenSees on the exported model.

    Uses the ``-fullGenLapack`` eigen solver, which accepts the singular lumped mass matrix.
    """
    ops = _build_in_opensees(bridge)
    lam = np.array(ops.eigen("-fullGenLapack", n))
    ops.wipe()
    return np.sqrt(lam) / (2 * np.pi)


def opensees_static(bridge: Bridge, nodal_loads: np.ndarray) -> np.ndarray:
    """Static displacements (all grillage DOFs ``[w, rx, ry]`` per node) computed by OpenSees
    under a global nodal load vector of the grillage's numbering."""
    ops = _build_in_opensees(bridge)
    n_nodes = len(nodal_loads) // 3
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for n in range(n_nodes):
        fz, mx, my = (float(v) for v in nodal_loads[3 * n:3 * n + 3])
        if fz or mx or my:
            ops.load(n + 1, 0.0, 0.0, fz, mx, my, 0.0)
    ops.system("BandGeneral")
    ops.numberer("RCM")
    ops.constraints("Plain")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees static analysis failed")
    u = np.array([[ops.nodeDisp(n + 1, d) for d in (3, 4, 5)] for n in range(n_nodes)])
    ops.wipe()
    return u.ravel()


def opensees_moving_loads(bridge: Bridge, nodal_loads: np.ndarray, dt_s: float,
                          record_nodes=None, rayleigh=(0.0, 0.0), out_dir=None):
    """Transient response in OpenSees to prescribed nodal load histories.

    ``nodal_loads`` (n_steps + 1, n_dof) in the grillage's DOF numbering (for example the
    wheel-load transfer of a moving force at every step); each loaded DOF gets a ``Path`` time
    series. Newmark average acceleration, ``algorithm Linear -factorOnce`` and a banded SPD
    system (OpenSees's fastest set-up for a linear transient). Returns the vertical
    displacement history (n_steps + 1, len(record_nodes)) of the given grillage nodes and the
    wall time of ``analyze`` alone.
    """
    import os
    import tempfile
    import time

    ops = _build_in_opensees(bridge)
    n_steps = nodal_loads.shape[0] - 1
    used = np.flatnonzero(np.any(nodal_loads != 0.0, axis=0))
    for tag, dof in enumerate(used, start=10):
        vals = nodal_loads[:, dof].tolist()
        ops.timeSeries("Path", tag, "-dt", dt_s, "-values", *vals)
        ops.pattern("Plain", tag, tag)
        comp = [0.0] * 6
        comp[2 + dof % 3] = 1.0            # grillage w, rx, ry -> OpenSees uz, rx, ry
        ops.load(int(dof // 3) + 1, *comp)
    a0, a1 = rayleigh
    if a0 or a1:
        ops.rayleigh(a0, a1, 0.0, 0.0)
    tmp = out_dir or tempfile.mkdtemp(prefix="ops_")
    path = os.path.join(tmp, "disp.out")
    n_nodes = nodal_loads.shape[1] // 3
    nodes = range(n_nodes) if record_nodes is None else record_nodes
    dofs = (3, 4, 5) if record_nodes is None else (3,)
    ops.recorder("Node", "-file", path, "-node", *[int(n) + 1 for n in nodes],
                 "-dof", *dofs, "disp")
    ops.system("BandSPD")
    ops.numberer("RCM")
    ops.constraints("Plain")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.algorithm("Linear", "-factorOnce")
    ops.analysis("Transient")
    t0 = time.perf_counter()
    ok = ops.analyze(n_steps, dt_s)
    wall = time.perf_counter() - t0
    ops.wipe()
    if ok != 0:
        raise RuntimeError("OpenSees transient analysis failed")
    w = np.loadtxt(path, ndmin=2)
    return np.vstack([np.zeros((1, w.shape[1])), w]), wall
