"""The ``grillage`` command line (also ``python -m grillage_lib``).

Every command exits 0 on success. On bad input it prints one message naming the file, the
field and what was expected, and exits 2 (``--debug`` shows the traceback instead).
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from . import units as U
from .units import InputError

EXIT_INPUT = 2


class CommandError(Exception):
    """A problem with the command's own arguments."""


def _parse_length(text, flag):
    return U.parse_quantity(text, "length", file="(command line)", field=flag)


def _parse_speed(text, flag):
    return U.parse_quantity(text, "speed", file="(command line)", field=flag, positive=True)


# ---- commands ---------------------------------------------------------------------------
def cmd_info(args):
    import pandas as pd

    from .assembly import assemble
    from .files.bridge_file import load_bridge

    b = load_bridge(args.bridge)
    model = assemble(b)
    g = model.grid
    si = args.units == "si"
    rows = []
    for k, gl in enumerate(b.girders):
        rows.append({
            "girder": gl.name, "line": k + 1,
            ("y_m" if si else "y_in"): gl.y_m if si else U.to_us(gl.y_m, "length_in"),
            ("E_pa" if si else "E_ksi"): gl.E_pa if si else U.to_us(gl.E_pa, "modulus_ksi"),
            ("I_m4" if si else "I_in4"): gl.I_m4 if si else U.to_us(gl.I_m4, "inertia_in4"),
            ("J_m4" if si else "J_in4"): gl.J_m4 if si else U.to_us(gl.J_m4, "inertia_in4"),
            ("mass_kg_m" if si else "mass_kip_s2_in2"):
                gl.mass_kg_m if si else U.to_us(gl.mass_kg_m, "mass_per_length_kip_s2_in2"),
            ("z_na_m" if si else "z_na_in"): gl.z_na_m if si else U.to_us(gl.z_na_m, "length_in"),
        })
    out = {
        "name": b.name,
        "span_in": U.to_us(b.span_m, "length_in"),
        "span_m": b.span_m,
        "skew_deg": float(np.degrees(b.skew_rad)),
        "n_girders": b.n_girders,
        "n_sections": g.n_sections,
        "n_nodes": g.n_nodes,
        "n_members": int(len(g.mem_nodes)),
        "n_dof_free": model.n_free,
        "total_mass_kip_s2_in": U.to_us(model.total_mass_kg, "mass_kip_s2_in"),
        "total_mass_kg": model.total_mass_kg,
        "mass_model": b.mass_model,
        "deck_edges_in": [U.to_us(b.left_edge_m, "length_in"), U.to_us(b.right_edge_m, "length_in")],
        "supports": "w and rx fixed at both bearing lines of every girder; ry "
                    + (f"on springs of {U.to_us(b.bearing_rot_stiffness_nm_rad, 'rot_kip_in_rad'):.6g}"
                       " kip*in/rad" if b.bearing_rot_stiffness_nm_rad else "free")
                    + (f"; the superstructure sways with the end rotation of "
                       f"{', '.join(b.girders[k].name for k in b.sway_girders)} (held along "
                       "the span at the bottom face)" if b.sway_girders else "")
                    + ("; downstand form: deck v fixed at the bearings (guided across), "
                       + ("the girders above held along the span at their bottom face"
                          if b.sway_girders else "the middle girder held along the span at "
                          "the cross-section's neutral axis") if g.downstand else ""),
        "form": b.form,
        "damping": {"model": b.damping.model, "ratio": b.damping.ratio,
                    "modes": list(b.damping.modes)},
        "girders": rows,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"{b.name}: span {out['span_in']:.1f} in ({b.span_m:.3f} m), skew {out['skew_deg']:.1f} deg, "
          f"{b.n_girders} girder lines, {g.n_sections} cross-sections")
    print(f"grid: {g.n_nodes} nodes, {out['n_members']} members, {model.n_free} free DOFs; "
          f"{b.mass_model} mass, total {out['total_mass_kip_s2_in']:.4g} kip*s^2/in "
          f"({model.total_mass_kg:.5g} kg)")
    print(f"supports: {out['supports']}")
    print(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.6g}"))


def cmd_modes(args):
    from .assembly import assemble
    from .files.bridge_file import load_bridge
    from .modal import solve_modes
    from .response import deflection, midspan_points

    if args.n < 1:
        raise CommandError("--n: expected a number of modes >= 1")
    b = load_bridge(args.bridge)
    model = assemble(b)
    modes = solve_modes(model, args.n)
    x, y = midspan_points(model)
    full = model.expand(modes.shapes)
    shapes = deflection(model, full, x, y)             # (n_girders, n_modes)
    scale = np.max(np.abs(full[0:3 * model.grid.n_nodes:3]), axis=0)   # largest nodal deflection
    shapes = shapes / np.where(scale > 0, scale, 1.0)
    out = {"frequencies_hz": modes.frequencies_hz.tolist(),
           "periods_s": (1 / modes.frequencies_hz).tolist(),
           "midspan_shape_by_girder": shapes.T.tolist(),
           "girders": [g.name for g in b.girders]}
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"{b.name}: {len(modes.frequencies_hz)} modes "
          "(midspan deflection by girder line, the mode's largest nodal deflection = 1)")
    head = "mode  f_hz      " + " ".join(f"{g.name:>7s}" for g in b.girders)
    print(head)
    for j, f in enumerate(modes.frequencies_hz):
        print(f"{j + 1:4d}  {f:8.4f}  " + " ".join(f"{v:7.3f}" for v in shapes[:, j]))


def _check_on_deck(bridge, wheel_y):
    """Wheels must stay on the deck where the bridge file gives its edges (engineering form, or
    deck_left_y / deck_right_y); otherwise a wheel beside the outer line is taken as carried by
    a cantilevered strip."""
    lo = bridge.deck_left_y_m if bridge.deck_left_y_m is not None else -np.inf
    hi = bridge.deck_right_y_m if bridge.deck_right_y_m is not None else np.inf
    off = (wheel_y < lo - 1e-9) | (wheel_y > hi + 1e-9)
    if np.any(off):
        raise CommandError(f"--lane-offset: wheels at y = {np.round(wheel_y[off] / U.IN, 1)} in "
                           f"fall off the deck ({lo / U.IN:.1f} to {hi / U.IN:.1f} in)")


def _vehicle_wheels(vehicle, front_axle_x, lane_offset_y):
    """Deck positions of every wheel with the first axle at ``front_axle_x``."""
    return front_axle_x - vehicle.wheel_x_m, lane_offset_y + vehicle.wheel_y_m


def cmd_static(args):
    from .assembly import assemble
    from .files.bridge_file import load_bridge
    from .files.vehicle_file import load_vehicle
    from .response import GirderGauge, deflection, midspan_points, static_wheels

    b = load_bridge(args.bridge)
    v = load_vehicle(args.vehicle)
    x_front = _parse_length(args.front_axle_at, "--front-axle-at")
    y_lane = b.centre_y_m if args.lane_offset is None else _parse_length(args.lane_offset,
                                                                         "--lane-offset")
    model = assemble(b)
    xw, yw = _vehicle_wheels(v, x_front, y_lane)
    _check_on_deck(b, yw)
    u = static_wheels(model, xw, yw, v.wheel_static_n)
    xm, ym = midspan_points(model)
    w_mid = deflection(model, u, xm, ym)
    w_nodes = u[0:3 * model.grid.n_nodes:3]
    strain = []
    for k, g in enumerate(b.girders):
        strain.append(float(GirderGauge(model, k, b.span_m / 2).strain(u, 0.0) * 1e6)
                      if np.isfinite(g.z_na_m) else None)
    si = args.units == "si"
    conv = (lambda v: v) if si else (lambda v: U.to_us(v, "length_in"))
    key = "m" if si else "in"
    on = (xw >= 0) & (xw <= b.span_m)
    out = {
        f"midspan_deflection_{key}": [float(conv(v)) for v in w_mid],
        f"max_deflection_{key}": float(conv(w_nodes.min())),
        "max_deflection_node": int(np.argmin(w_nodes)) + 1,
        "midspan_strain_bottom_ue": strain,
        "girders": [g.name for g in b.girders],
        f"front_axle_x_{key}": float(conv(x_front)),
        f"lane_offset_{key}": float(conv(y_lane)),
        "wheels_on_span": int(on.sum()),
        "load_on_span_kip": float(U.to_us(v.wheel_static_n[on].sum(), "force_kip")),
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"{b.name} under {v.name}: front axle at {out[f'front_axle_x_{key}']:.2f} {key}, "
          f"lane offset {out[f'lane_offset_{key}']:.2f} {key}, "
          f"{out['load_on_span_kip']:.2f} kip on the span")
    print(f"{'girder':>8s} {'w_mid_' + key:>12s} {'strain_bottom_ue':>17s}")
    for name, w, e in zip(out["girders"], out[f"midspan_deflection_{key}"], strain):
        print(f"{name:>8s} {w:12.6f} {e if e is not None else float('nan'):17.3f}")
    print(f"max deflection {out[f'max_deflection_{key}']:.6f} {key} at node "
          f"{out['max_deflection_node']}")


def simulation_table(result, model, vehicle, si=False):
    """The time histories of a run as a table with the unit in every column name."""
    import pandas as pd

    L = (lambda v: v) if si else (lambda v: U.to_us(v, "length_in"))
    lu, au, vu = ("m", "m_s2", "m_s") if si else ("in", "in_s2", "in_s")
    cols = {"time_s": result.time_s, f"front_axle_x_{lu}": L(result.front_axle_x_m)}
    for k in range(model.grid.n_girders):
        name = f"mid_g{k + 1}"
        cols[f"w_{name}_{lu}"] = L(result.disp[name])
        cols[f"v_{name}_{vu}"] = L(result.vel[name])
        cols[f"a_{name}_{au}"] = L(result.acc[name])
        if f"strain_{name}" in result.disp:
            cols[f"strain_{name}_ue"] = result.disp[f"strain_{name}"] * 1e6
    if vehicle.is_dynamic:
        for j in range(result.body_z_m.shape[1]):
            cols[f"body{j + 1}_z_{lu}"] = L(result.body_z_m[:, j])
            cols[f"body{j + 1}_a_{au}"] = L(result.body_a_m_s2[:, j])
    fu = "kN" if si else "kip"
    for i in range(result.wheel_force_n.shape[1]):
        f = result.wheel_force_n[:, i]
        cols[f"wheel{i + 1}_force_{fu}"] = f / 1000 if si else U.to_us(f, "force_kip")
    return pd.DataFrame(cols)


def cmd_simulate(args):
    import time
    import warnings

    from .assembly import assemble
    from .dynamics import simulate
    from .files.bridge_file import load_bridge
    from .files.output import write_table_atomic
    from .files.vehicle_file import load_vehicle

    b = load_bridge(args.bridge)
    v = load_vehicle(args.vehicle)
    speed = _parse_speed(args.speed, "--speed")
    y_lane = None if args.lane_offset is None else _parse_length(args.lane_offset, "--lane-offset")
    try:                      # a plain number is in seconds, as the option says; or "1 ms"
        dt = float(args.dt)
    except ValueError:
        dt = U.parse_quantity(args.dt, "time", file="(command line)", field="--dt")
    if not dt > 0:
        raise CommandError(f"--dt: expected a positive time step in s, got {args.dt}")
    approach = _parse_length(args.approach, "--approach")
    model = assemble(b)
    y = b.centre_y_m if y_lane is None else y_lane
    _check_on_deck(b, y + v.wheel_y_m)
    roughness = args.roughness
    if roughness.lower() != "none" and roughness.upper() not in "ABCDEFGH":
        from pathlib import Path
        if not Path(roughness).exists():
            raise CommandError(f"--roughness: expected none, an ISO 8608 class A..H or an existing "
                               f"profile file, got {roughness!r}")
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate(model, v, speed, lane_offset_m=y_lane, road=roughness, seed=args.seed,
                     dt_s=dt, approach_m=approach, method=args.method,
                     free_vibration_s=args.free_vibration)
    wall = time.perf_counter() - t0
    for w in caught:
        print(f"grillage simulate: warning: {w.message}", file=sys.stderr)
    si = args.units == "si"
    table = simulation_table(r, model, v, si=si)
    if args.out:
        write_table_atomic(table, args.out)
    w_all = np.array([r.disp[f"mid_g{k + 1}"] for k in range(b.n_girders)])
    a_all = np.array([r.acc[f"mid_g{k + 1}"] for k in range(b.n_girders)])
    lu, au = ("m", "m_s2") if si else ("in", "in_s2")
    conv = (lambda x: x) if si else (lambda x: U.to_us(x, "length_in"))
    out = {
        f"max_abs_deflection_{lu}": float(conv(np.abs(w_all).max())),
        f"max_abs_accel_{au}": float(conv(np.abs(a_all).max())),
        f"min_deflection_{lu}": float(conv(w_all.min())),
        "steps": int(r.steps), "dt_s": float(r.dt_s), "wall_s": wall,
        "method": r.method, "n_modes": int(r.n_modes), "cutoff_hz": float(r.cutoff_hz),
        "iterations_max": int(r.iterations.max()),
        "iterations_mean": float(r.iterations[1:].mean()) if r.steps else 0.0,
        "lost_contact": [{"wheel": i + 1, "t_s": t} for i, t in r.lost_contact],
        "out": args.out,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"{b.name} under {v.name} at {U.to_us(speed, 'speed_mph'):.1f} mph, roughness "
          f"{roughness}: {r.steps} steps of {r.dt_s:g} s ({r.method}, {r.n_modes} "
          f"{'modes' if r.method == 'modal' else 'DOFs'}) in {wall:.3f} s")
    print(f"max |deflection| {out[f'max_abs_deflection_{lu}']:.5f} {lu}, max |acceleration| "
          f"{out[f'max_abs_accel_{au}']:.4g} {au.replace('_', '/')} (girder midspans)")
    if r.lost_contact:
        print(f"{len(r.lost_contact)} wheel(s) lost contact")
    if args.out:
        print(f"wrote {args.out}")


def cmd_export_opensees(args):
    from .files.bridge_file import load_bridge
    from .files.output import write_atomic
    from .opensees_export import opensees_script

    b = load_bridge(args.bridge)
    text = opensees_script(b)
    if args.out:
        write_atomic(args.out, text)
        print(f"wrote {args.out}")
    else:
        sys.stdout.write(text)


# ---- parser -----------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="grillage", description=__doc__.splitlines()[0])
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("--json", action="store_true", help="print JSON")
        sp.add_argument("--units", choices=["us", "si"], default="us")
        sp.add_argument("--debug", action="store_true", help="show tracebacks")

    sp = sub.add_parser("info", help="member properties, mass, grid, supports")
    sp.add_argument("bridge"); common(sp); sp.set_defaults(func=cmd_info)
    sp = sub.add_parser("modes", help="natural frequencies and mode shapes")
    sp.add_argument("bridge"); sp.add_argument("--n", type=int, default=6); common(sp)
    sp.set_defaults(func=cmd_modes)
    sp = sub.add_parser("static", help="static response to a vehicle's axle loads")
    sp.add_argument("bridge"); sp.add_argument("--vehicle", required=True)
    sp.add_argument("--front-axle-at", required=True, help='position of the first axle, e.g. "46 ft"')
    sp.add_argument("--lane-offset", default=None, help='vehicle centre line y, e.g. "120 in"')
    common(sp); sp.set_defaults(func=cmd_static)
    sp = sub.add_parser("simulate", help="coupled vehicle-bridge time history")
    sp.add_argument("bridge"); sp.add_argument("--vehicle", required=True)
    sp.add_argument("--speed", required=True, help='e.g. "60 mph" or "100 km/h"')
    sp.add_argument("--lane-offset", default=None, help='vehicle centre line y, e.g. "120 in"')
    sp.add_argument("--roughness", default="none", help="none, an ISO 8608 class A..H, or a "
                    "profile file (CSV x_<u>,left_<u>,right_<u>)")
    sp.add_argument("--seed", type=int, default=1, help="seed of the random profile")
    sp.add_argument("--dt", default="0.001", help="time step in s (default 0.001)")
    sp.add_argument("--approach", default="100 in", help="distance of the first axle before the "
                    "first bearing line at the start (default 100 in, thesis 4.8)")
    sp.add_argument("--free-vibration", type=float, default=1.0,
                    help="seconds simulated after the last axle leaves (default 1)")
    sp.add_argument("--method", choices=["modal", "full"], default="modal")
    sp.add_argument("--out", default=None, help="CSV, or Parquet for .parquet")
    common(sp); sp.set_defaults(func=cmd_simulate)
    sp = sub.add_parser("export-opensees", help="an OpenSeesPy script of the identical grillage")
    sp.add_argument("bridge"); sp.add_argument("--out", default=None); common(sp)
    sp.set_defaults(func=cmd_export_opensees)
    from .sweep import add_parser as add_sweep
    add_sweep(sub, common)
    from .diagnosis.command import add_parser as add_diagnose
    add_diagnose(sub, common)
    from .diagnosis.check_command import add_parser as add_check
    add_check(sub, common)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:          # argparse already printed its one-line usage error
        return int(exc.code or 0)
    try:
        rc = args.func(args)
        return rc if isinstance(rc, int) else 0     # a command may return its exit status
    except (InputError, CommandError) as exc:
        if args.debug:
            raise
        print(f"grillage {args.command}: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except (ValueError, KeyError, OSError) as exc:
        if args.debug:
            raise
        print(f"grillage {args.command}: {exc}", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
