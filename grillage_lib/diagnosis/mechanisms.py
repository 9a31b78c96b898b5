"""The library of candidate physics: one model extension per mechanism id (the book's "grillage diagnose" page lists them).

Each mechanism is a change a user could make by hand to the public objects, with physical
parameters (reported under the report's names and units), bounds, a null value (the
engineer's model) and a documented signature in the recordings. ``MECHANISMS`` lists them;
:func:`realise` applies a set of (candidate, values) to the engineer's model.

Fit coordinates differ from report units where that makes the response nearly linear: the
bearing restraint is fitted as a fixity ``p = k / (k + k_ref)`` (``k_ref = 2 EI / L`` of the
average girder, the end stiffness at which a propped beam's end moment is half the fixed-end
moment), factors and the damping ratio on a log scale.

Priors (documented values, not fitted) where a mechanism needs more than its parameter:

* ``vehicle_interaction``: each axle a quarter vehicle with 10 % of the axle's mass unsprung
  (heavy trucks 8-12 %, Cebon 1999), tires stiff enough for a 0.95 in static deflection
  (5,000 lb/in per tire under a 4.75 kip wheel, thesis 3.3.1); the body bounce frequency
  (suspension and tire in series) is the parameter, bounded 1.0-3.2 Hz (body modes 1.5-4 Hz,
  capped where the suspension would have to be stiffer than the tires), and the suspension's
  viscous damping ratio a second one (start 7.5 % of critical, 5-10 % typical of steel
  suspensions, Cebon 1999; bounded 2-40 %), since the interaction's size depends on it as much;
* ``joint_bump``: a smooth step over 3 in (an expansion joint's gap); for a moving-force
  vehicle the bump acts through the same prior quarter vehicles with a 2.0 Hz body, and its
  effect (bumped minus smooth) is added to the moving-force response.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from dataclasses import replace as dc_replace

import numpy as np

from ..bridge import Damping, StiffnessModifier
from ..road import RoadTracks
from ..vehicles import AxleSpec, G_ACC, natural_frequencies, sprung_mass, static_axle_loads

from ..units import FT, IN, KIP, MPH, PSF_MASS as PSF_KG_M2  # noqa: F401  (1 lb/ft^2 in kg/m^2)
KIP_IN = KIP * IN                # N m per kip in

PRIOR_UNSPRUNG = 0.10
PRIOR_TIRE_DEFL_M = 0.95 * IN
PRIOR_BODY_ZETA = 0.075
PRIOR_BUMP_BODY_HZ = 2.0
PRIOR_RAMP_M = 3.0 * IN
# standard deviations of the priors (uniform over the typical range: unsprung 8-12 % of the
# axle's mass, static tire deflection 0.8-1.1 in, joint gap 2-6 in), propagated into the
# fitted parameters' uncertainty
PRIOR_SD = {"unsprung_frac": 0.04 / math.sqrt(12), "tire_defl_m": 0.3 * IN / math.sqrt(12),
            "ramp_m": 4.0 * IN / math.sqrt(12)}


@dataclass
class Param:
    name: str                  # report name
    x0: float                  # null value (fit coordinates)
    lo: float
    hi: float
    step: float                # screening step (fit coordinates, signed: the likely side)
    to_report: object = None   # fit coordinate -> report value
    units: str = ""

    def report(self, x):
        return float(self.to_report(x)) if self.to_report else float(x)


@dataclass
class Candidate:
    mech: "Mechanism"
    label: str
    choice: dict
    params: list
    n_alternatives: int = 1
    layer: str = "bridge"      # bridge | vehicle | road | kinematics | instrument
    data: dict = field(default_factory=dict)

    @property
    def id(self):
        return self.mech.id

    @property
    def x0(self):
        return np.array([p.x0 for p in self.params])

    def key(self, x):
        ov = tuple(sorted(self.data.get("override", {}).items()))
        return (self.label,) + ov + tuple(round(float(v), 12) for v in np.atleast_1d(x))

    def priors(self):
        """The priors this candidate rests on: name -> (value, standard deviation)."""
        if self.id == "vehicle_interaction":
            return {"unsprung_frac": (PRIOR_UNSPRUNG, PRIOR_SD["unsprung_frac"]),
                    "tire_defl_m": (PRIOR_TIRE_DEFL_M, PRIOR_SD["tire_defl_m"])}
        if self.id == "joint_bump":
            return {"ramp_m": (PRIOR_RAMP_M, PRIOR_SD["ramp_m"])}
        return {}

    def with_prior(self, name, value):
        import dataclasses
        return dataclasses.replace(self, data={**self.data, "override": {
            **self.data.get("override", {}), name: value}})


@dataclass
class Mechanism:
    id: str
    title: str
    layer: str
    signature: str
    explanation: str


MECHANISMS = {m.id: m for m in [
    Mechanism("bearing_restraint", "rotational restraint at frozen or friction bearings", "bridge",
              "quasi-static response lower everywhere, most near the bearings, where the "
              "strain turns hogging; frequencies up",
              "The bearings resist rotation: about {rotational_stiffness_kip_in_per_rad:.3g} "
              "kip in/rad at every girder end. Model them as rotational springs "
              "([supports] rotational_stiffness) or free the bearings before relying on "
              "simple-span moments."),
    Mechanism("barrier_participation", "barriers or parapets acting with the fascia girders",
              "bridge",
              "the fascia girders carry more of the load and strain less for their share; "
              "interior girders unchanged or lower; torsional frequencies up",
              "The barriers act with the fascia girders with about {stiffness_fraction:.0%} of "
              "their composite stiffness. Count them in the fascia girders' section "
              "([[barriers]] acts = true) for service checks; do not rely on them for strength."),
    Mechanism("composite_loss", "partial composite action between slab and girder", "bridge",
              "every girder more flexible and its neutral axis lower: bottom-flange strains up "
              "more than deflections, web strains relatively more; frequencies down",
              "Composite action is partial: about {composite_fraction:.0%} of full. Inspect the "
              "shear connectors and the slab-girder interface; rate the girders on the "
              "reduced section."),
    Mechanism("girder_damage", "stiffness loss along part of one girder", "bridge",
              "one girder more flexible over part of its length: its gauges and deflection "
              "up when the vehicle is over the damaged part, neighbours down; the change "
              "follows the vehicle's position",
              "Girder {girder} has lost about {stiffness_loss:.0%} of its bending stiffness "
              "between {x_start_ft:.1f} ft and {x_end_ft:.1f} ft. Inspect that length (cracks, "
              "section loss, corrosion) before the next rating."),
    Mechanism("added_mass", "non-structural mass (overlay, utilities, wearing surface)", "bridge",
              "quasi-static response unchanged; all frequencies lower by the same ratio, "
              "so the free vibration drifts out of phase",
              "The deck carries about {added_mass_psf:.3g} psf more than the model (overlay, "
              "wearing surface, utilities). Add it to the dead load and to the mass."),
    Mechanism("diaphragm_stiffness", "cross-frames or diaphragms stiffening transverse "
              "distribution", "bridge",
              "load shared across the girders differently: the loaded girders strain "
              "{direction} and the far ones the opposite; torsional frequencies move",
              "The transverse load distribution is {transverse_stiffness_factor:.2g} times as "
              "stiff as modelled (cross-frames, diaphragms, deck cracking). Use it in the "
              "distribution factors."),
    Mechanism("damping", "damping other than assumed", "bridge",
              "quasi-static response unchanged; the free vibration decays faster or slower",
              "The bridge's damping is about {damping_ratio:.2%} of critical, not the "
              "modelled value: use it for vibration serviceability."),
    Mechanism("lateral_offset", "vehicle running off the stated path", "kinematics",
              "girders on one side up, the other side down, the same way in every run",
              "The vehicle ran about {offset_in:+.1f} in (toward increasing y) off the stated "
              "paths: correct the paths before using the runs."),
    Mechanism("speed_error", "vehicle speed other than logged", "kinematics",
              "every run's passage lasts longer or shorter than its logged speed gives",
              "The vehicle's speed was about {speed_factor:.3f} times the logged speeds: "
              "check the speed measurement."),
    Mechanism("joint_bump", "a step or bump at the approach or expansion joint", "road",
              "a burst of dynamic response when the axles cross the joint, at the vehicle's "
              "hop and body frequencies and the bridge's; quasi-static response unchanged",
              "There is a step of about {bump_height_in:+.2f} in {joint_where}: grind or "
              "repair the joint; include it when predicting dynamic amplification."),
    Mechanism("vehicle_interaction", "vehicle dynamics (sprung masses) where a moving force "
              "was assumed", "vehicle",
              "response oscillating at the vehicle's body frequency while it is on the span, "
              "growing with speed; quasi-static crawl runs unchanged",
              "The test vehicle's dynamics matter: body bounce about {body_frequency_hz:.2f} "
              "Hz. Model it as a sprung vehicle when comparing with fast runs."),
    Mechanism("sensor_drift", "a gauge's zero drifting during a run (instrumentation, not "
              "structure)", "instrument",
              "one channel's residual grows linearly in time, before, during and after "
              "the passage; no other channel shares it",
              "Sensor {sensor} drifts by about {drift_per_s:.3g} {units}/s: re-zero or "
              "replace it; it is not the structure."),
    Mechanism("sensor_gain", "gauge factor or calibration error on one sensor "
              "(instrumentation)", "instrument",
              "one channel's whole response scaled by a constant; its neighbours agree with "
              "the model",
              "Sensor {sensor} reads {gain:.3f} times the true value: check its gauge factor "
              "or calibration; it is not the structure."),
]}


# ---------------------------------------------------------------------------- context
@dataclass
class Context:
    bridge: object                 # the engineer's Bridge
    doc: dict | None               # the engineering-form document, if the file was one
    sensors: list                  # SensorSpec
    vehicles: dict                 # run id -> Vehicle (from the recordings)
    runs: list                     # RunData
    barrier: dict = None           # fascia k -> (dI, dz) of the composite barrier
    composite: dict = None         # {"c0": .., "dI": array, "dz": array}
    k_ref: float = 1.0
    notes: list = field(default_factory=list)


def engineering_sensitivities(ctx: Context):
    """Per-girder changes of I and z_na for barrier participation and composite action, by
    compiling the engineering document with the barriers composite (0 and 100 %) and with
    composite action 0 and 100 % (both are linear in their fraction in the compiler)."""
    from ..files.bridge_file import bridge_from_dict

    doc = ctx.doc
    if doc is None:
        ctx.notes.append("barrier_participation and composite_loss need the engineering form of "
                         "the bridge file (sections, deck, barriers); not tried")
        return
    b = ctx.bridge
    if doc.get("barriers"):
        d0 = copy.deepcopy(doc)
        d1 = copy.deepcopy(doc)
        for bar in d0["barriers"]:
            bar["acts"] = False
        for bar in d1["barriers"]:
            bar["acts"] = True
            bar["composite"] = True
            bar["stiffness_fraction"] = "100 %"
        try:
            b0 = bridge_from_dict(d0, file="bridge.toml")
            b1 = bridge_from_dict(d1, file="bridge.toml")
        except Exception as exc:                          # a barrier without a profile or I
            ctx.notes.append(f"barrier_participation not tried: {exc}")
        else:
            out = {}
            for k in range(b.n_girders):
                dI = b1.girders[k].I_m4 - b0.girders[k].I_m4
                if dI > 0:
                    f0 = (b.girders[k].I_m4 - b0.girders[k].I_m4) / dI
                    out[k] = (dI, b1.girders[k].z_na_m - b0.girders[k].z_na_m, f0)
            ctx.barrier = out or None
    try:
        c0 = float(str(doc.get("composite", {}).get("fraction", "100 %")).strip(" %")) / 100.0
    except ValueError:
        c0 = 1.0
    dA = copy.deepcopy(doc)
    dB = copy.deepcopy(doc)
    dA.setdefault("composite", {})["fraction"] = "0 %"
    dB.setdefault("composite", {})["fraction"] = "100 %"
    bA = bridge_from_dict(dA, file="bridge.toml")
    bB = bridge_from_dict(dB, file="bridge.toml")
    ctx.composite = {"c0": c0,
                     "dI": np.array([gb.I_m4 - ga.I_m4 for ga, gb in zip(bA.girders, bB.girders)]),
                     "dz": np.array([gb.z_na_m - ga.z_na_m for ga, gb in zip(bA.girders, bB.girders)])}


# ---------------------------------------------------------------------------- the model state
@dataclass
class State:
    bridge: object
    bkey: tuple = ()
    vehicle_fn: object = None      # (vehicle) -> vehicle
    vkey: tuple = ()
    road: object = None
    rkey: tuple = ()
    bump_effect: tuple = ()        # (h_m, joint, ramp_m) for a moving-force vehicle
    speed_factor: float = 1.0
    lane_shift: float = 0.0
    gains: np.ndarray = None
    drifts: np.ndarray = None


def sprung_version(vehicle, f_body_hz, unsprung_frac=PRIOR_UNSPRUNG,
                   tire_defl_m=PRIOR_TIRE_DEFL_M, zeta_body=PRIOR_BODY_ZETA):
    """Quarter vehicles with the moving-force vehicle's axles (see the module's priors)."""
    xs, loads = static_axle_loads(vehicle)
    axles = []
    for a, (x, P) in enumerate(zip(xs, loads)):
        wy = vehicle.wheel_y_m[vehicle.wheel_axle == a]
        gm = float(np.ptp(wy)) if len(wy) > 1 else 0.0
        mt = P / G_ACC
        mu = unsprung_frac * mt
        ms = mt - mu
        kt = P / tire_defl_m
        keff = min(ms * (2 * math.pi * f_body_hz) ** 2, 0.95 * kt)
        ks = 1.0 / (1.0 / keff - 1.0 / kt)
        axles.append(AxleSpec(x_m=float(x), load_n=float(P), gauge_m=gm, sprung_mass_kg=ms,
                              unsprung_mass_kg=mu, suspension_k=ks,
                              suspension_c=2 * zeta_body * math.sqrt(keff * ms), tire_k=kt))
    return sprung_mass(axles, name=f"{vehicle.name} (sprung, diagnosis prior)")


def body_frequency(vehicle) -> float:
    fr = [m.frequency_hz for m in natural_frequencies(vehicle) if "body" in m.label]
    return float(np.mean(fr)) if fr else float("nan")


JOINTS = ("x0", "xL", "both")   # the step at the near joint, the far one, or the deck's ends


def joint_steps(bridge, joint):
    """The road's steps ((x_m, sign), ...) for a joint choice, a rise of the road by ``sign * h``
    in +x at each: ``x0`` the deck h above the approach at x = 0, ``xL`` the approach at x = L h
    above the deck (a -x run entering there steps down by h), ``both`` the deck h above both
    approaches (an approach slab settled at each abutment: every run steps up by h as it enters,
    whichever its direction)."""
    L = bridge.span_m
    return {"x0": ((0.0, 1.0),), "xL": ((L, 1.0),), "both": ((0.0, 1.0), (L, -1.0))}[joint]


def joint_road(bridge, h_m, joint="x0", ramp_m=PRIOR_RAMP_M):
    """Both wheel tracks with a smooth step of ``h_m`` over ``ramp_m`` at each of the joint
    choice's steps (:func:`joint_steps`), the cubic ``3 s^2 - 2 s^3`` across the gap."""
    steps = joint_steps(bridge, joint)
    xs = [x for x, _ in steps]
    edges = [-300.0] + [v for x in xs for v in (x - 0.5, x + 0.5)] + [bridge.span_m + 600.0]
    parts = []
    for i in range(len(edges) - 1):
        fine = i % 2 == 1                          # the metre about a joint
        n = 1001 if fine else 300
        seg = np.linspace(edges[i], edges[i + 1], n)
        parts.append(seg if i == 0 else seg[1:])
    x = np.concatenate(parts)
    z = np.zeros_like(x)
    for xj, sign in steps:
        s = np.clip((x - xj + 0.5 * ramp_m) / ramp_m, 0.0, 1.0)
        z += sign * h_m * (3 * s ** 2 - 2 * s ** 3)
    return RoadTracks(x, z.copy(), z.copy())


def realise(ctx: Context, active) -> State:
    """The engineer's model with the active (candidate, values) applied."""
    b = ctx.bridge
    ns = len(ctx.sensors)
    st = State(bridge=b, gains=np.ones(ns), drifts=np.zeros(ns))
    bkey, vkey, rkey = [], [], []
    for cand, x in active:
        x = np.atleast_1d(np.asarray(x, float))
        mid = cand.id
        if cand.layer == "bridge":
            bkey.append(cand.key(x))
        if mid == "bearing_restraint":
            p = float(x[0])
            k = ctx.k_ref * p / max(1.0 - p, 1e-9)
            b = b.replace(bearing_rot_stiffness_nm_rad=ctx.bridge.bearing_rot_stiffness_nm_rad + k)
        elif mid == "barrier_participation":
            gs = list(b.girders)
            f0 = float(np.mean([v[2] for v in ctx.barrier.values()]))
            for k, (dI, dz, _) in ctx.barrier.items():
                # the fraction acting beyond the model's own barrier stiffness (whatever form
                # it has), reported on top of the model's equivalent fraction f0 (their mean
                # over the fascias; 0 when the model counts no barrier stiffness)
                df = float(x[0]) - f0
                gs[k] = dc_replace(gs[k], I_m4=max(gs[k].I_m4 + df * dI, 1e-9 * gs[k].I_m4),
                                   z_na_m=gs[k].z_na_m + df * dz)
            b = b.replace(girders=tuple(gs))
        elif mid == "composite_loss":
            dc = float(x[0]) - ctx.composite["c0"]
            gs = [dc_replace(g, I_m4=max(g.I_m4 + dc * dI, 1e-9 * g.I_m4), z_na_m=g.z_na_m + dc * dz)
                  for g, dI, dz in zip(b.girders, ctx.composite["dI"], ctx.composite["dz"])]
            b = b.replace(girders=tuple(gs))
        elif mid == "girder_damage":
            k, x0m, x1m = cand.choice["k"], cand.choice["x0_m"], cand.choice["x1_m"]
            loss = float(np.clip(x[0], 0.0, 0.95))
            b = b.replace(modifiers=b.modifiers + (StiffnessModifier(k, x0m, x1m, 1 - loss),))
        elif mid == "added_mass":
            w = cand.data["widths"]
            gs = [dc_replace(g, mass_kg_m=g.mass_kg_m + float(x[0]) * PSF_KG_M2 * wk)
                  for g, wk in zip(b.girders, w)]
            b = b.replace(girders=tuple(gs))
        elif mid == "diaphragm_stiffness":
            from .budget import transverse_scaled
            b = transverse_scaled(b, float(x[0]))
        elif mid == "damping":
            d = b.damping
            b = b.replace(damping=Damping(d.model, float(math.exp(x[0])), d.modes))
        elif mid == "lateral_offset":
            st.lane_shift += float(x[0]) * IN
        elif mid == "speed_error":
            st.speed_factor *= float(x[0])
        elif mid == "joint_bump":
            h = float(x[0]) * IN
            xj = cand.choice["joint"]
            ramp = cand.data.get("override", {}).get("ramp_m", PRIOR_RAMP_M)
            if cand.data.get("sprung_file"):
                st.road = joint_road(ctx.bridge, h, xj, ramp)
                rkey.append(cand.key(x))
            else:
                st.bump_effect = (h, xj, ramp)
        elif mid == "vehicle_interaction":
            fb = float(x[0])
            zb = float(math.exp(x[1])) if len(x) > 1 else PRIOR_BODY_ZETA
            ov = cand.data.get("override", {})
            uf = ov.get("unsprung_frac", PRIOR_UNSPRUNG)
            td = ov.get("tire_defl_m", PRIOR_TIRE_DEFL_M)
            st.vehicle_fn = (lambda v, fb=fb, zb=zb, uf=uf, td=td:
                             sprung_version(v, fb, unsprung_frac=uf, tire_defl_m=td, zeta_body=zb))
            vkey.append(cand.key(x))
        elif mid == "sensor_gain":
            st.gains[cand.choice["j"]] *= float(x[0])
        elif mid == "sensor_drift":
            st.drifts[cand.choice["j"]] += float(x[0]) * ctx.sensors[cand.choice["j"]].to_si
    st.bridge = b
    st.bkey = tuple(sorted(bkey))
    st.vkey = tuple(vkey)
    st.rkey = tuple(rkey)
    return st


# ---------------------------------------------------------------------------- candidates
def _tributary_widths(b):
    """Deck width between the fascia girders carried by each line (added mass)."""
    ys = b.girder_y_m
    w = np.zeros(len(ys))
    for k in range(len(ys)):
        if k > 0:
            w[k] += 0.5 * (ys[k] - ys[k - 1])
        if k < len(ys) - 1:
            w[k] += 0.5 * (ys[k + 1] - ys[k])
    return w


def candidates(ctx: Context) -> list[Candidate]:
    """Every candidate the library offers for this bridge and these recordings (girder damage
    is screened separately, see :mod:`select`)."""
    b = ctx.bridge
    M = MECHANISMS
    out = []
    EI = np.mean([g.E_pa * g.I_m4 for g in b.girders])
    ctx.k_ref = 2.0 * EI / b.span_m
    kref = ctx.k_ref
    out.append(Candidate(M["bearing_restraint"], "bearing_restraint", {}, [
        Param("rotational_stiffness_kip_in_per_rad", 0.0, 0.0, 0.95, 0.05,
              lambda p: kref * p / max(1 - p, 1e-9) / KIP_IN, "kip in/rad")]))
    if ctx.barrier:
        f0 = float(np.mean([v[2] for v in ctx.barrier.values()]))
        out.append(Candidate(M["barrier_participation"], "barrier_participation", {}, [
            Param("stiffness_fraction", f0, 0.0, 1.0, 0.2 if f0 < 0.8 else -0.2)]))
    if ctx.composite is not None and np.any(ctx.composite["dI"] > 0):
        c0 = ctx.composite["c0"]
        out.append(Candidate(M["composite_loss"], "composite_loss", {}, [
            Param("composite_fraction", c0, 0.0, 1.0, -0.1 if c0 > 0.2 else 0.1)]))
    out.append(Candidate(M["added_mass"], "added_mass", {}, [
        Param("added_mass_psf", 0.0, 0.0, 150.0, 5.0, None, "psf")],
        data={"widths": _tributary_widths(b)}))
    if b.n_girders > 1 and b.transverse is not None:
        out.append(Candidate(M["diaphragm_stiffness"], "diaphragm_stiffness", {}, [
            Param("transverse_stiffness_factor", 0.0, math.log(0.1), math.log(20.0), 0.4,
                  math.exp)]))
    z0 = b.damping.ratio if b.damping.ratio > 0 else 0.02
    out.append(Candidate(M["damping"], "damping", {}, [
        Param("damping_ratio", math.log(z0), math.log(1e-3), math.log(0.2), 0.25, math.exp)]))
    logged_lane = [r for r in ctx.runs if not r.lane_blank and not r.heldout]
    if logged_lane:
        out.append(Candidate(M["lateral_offset"], "lateral_offset", {}, [
            Param("offset_in", 0.0, -60.0, 60.0, 1.0, None, "in")], layer="kinematics"))
    logged_speed = [r for r in ctx.runs if not r.speed_blank and not r.heldout]
    if logged_speed:
        out.append(Candidate(M["speed_error"], "speed_error", {}, [
            Param("speed_factor", 1.0, 0.7, 1.4, 0.002)], layer="kinematics"))
    sprung_file = any(v.is_dynamic for v in ctx.vehicles.values())
    # a step excites the bridge only where a run enters over it (an axle leaving the deck
    # loads it no more): x = 0 needs a +x run, x = L a -x run, and the deck standing above both
    # approaches differs from either alone only when the runs go both ways
    dirs = {r.direction for r in ctx.runs if not r.heldout}
    joints = [j for j, need in (("x0", {1}), ("xL", {-1}), ("both", {1, -1})) if need <= dirs]
    for nm in joints:
        out.append(Candidate(M["joint_bump"], f"joint_bump[{nm}]",
            {"joint": nm, "x_joint_m": {"x0": 0.0, "xL": b.span_m}.get(nm)}, [
            Param("bump_height_in", 0.0, -2.0, 2.0, 0.2, None, "in")],
            n_alternatives=len(joints), layer="road", data={"sprung_file": sprung_file}))
    if not sprung_file:
        out.append(Candidate(M["vehicle_interaction"], "vehicle_interaction", {}, [
            Param("body_frequency_hz", float("nan"), 1.0, 3.2, 0.1, None, "Hz"),
            Param("body_damping_ratio", math.log(PRIOR_BODY_ZETA), math.log(0.02),
                  math.log(0.4), 0.3, math.exp)], layer="vehicle"))
    else:
        ctx.notes.append("vehicle_interaction not tried: the recordings' vehicle is already "
                         "a dynamic (sprung) vehicle")
    ns = len(ctx.sensors)
    for j, s in enumerate(ctx.sensors):
        out.append(Candidate(M["sensor_gain"], f"sensor_gain[{s.id}]", {"sensor": s.id, "j": j}, [
            Param("gain", 1.0, 0.3, 3.0, 0.05)], n_alternatives=ns, layer="instrument"))
        out.append(Candidate(M["sensor_drift"], f"sensor_drift[{s.id}]", {"sensor": s.id, "j": j}, [
            Param("drift_per_s", 0.0, -1e6, 1e6, 1.0, None, s.units)], n_alternatives=ns,
            layer="instrument"))
    return out


def damage_candidate(ctx: Context, k: int, i0: int, i1: int, n_alt: int) -> Candidate:
    """Girder line k (0-based) losing stiffness over elements i0..i1-1 (cross-sections i0..i1)."""
    b = ctx.bridge
    s = b.x_nodes_m
    x0, x1 = float(s[i0]), float(s[i1])
    return Candidate(MECHANISMS["girder_damage"],
                     f"girder_damage[{b.girders[k].name}:{x0 / FT:.1f}-{x1 / FT:.1f}ft]",
                     {"k": k, "x0_m": x0, "x1_m": x1, "i0": i0, "i1": i1,
                      "girder": b.girders[k].name},
                     [Param("stiffness_loss", 0.0, 0.0, 0.9, 0.1)], n_alternatives=n_alt)


def report_parameters(cand: Candidate, x, sd=None, extra=None):
    """Parameters and uncertainties in the report's names (sd: fit-coordinate SDs)."""
    x = np.atleast_1d(np.asarray(x, float))
    params, unc = {}, {}
    for i, p in enumerate(cand.params):
        v = p.report(x[i])
        params[p.name] = v
        if sd is not None and np.isfinite(sd[i]):
            h = max(1e-6, 1e-4 * max(abs(x[i]), 1.0))
            lo = max(p.lo, x[i] - h)
            hi = min(p.hi, x[i] + h)
            dv = (p.report(hi) - p.report(lo)) / (hi - lo) if hi > lo else 1.0
            unc[p.name] = abs(dv) * float(sd[i])
    if cand.id in ("sensor_gain", "sensor_drift"):
        params = {"sensor": cand.choice["sensor"], **params}
    if cand.id == "girder_damage":
        params = {"girder": cand.choice["girder"],
                  "x_start_ft": cand.choice["x0_m"] / FT, "x_end_ft": cand.choice["x1_m"] / FT,
                  **params}
    if cand.id == "joint_bump":
        j = cand.choice["joint"]
        params["joint"] = j
        if j != "both":
            params["joint_x_ft"] = cand.choice["x_joint_m"] / FT
    if extra:
        params.update(extra.get("params", {}))
        unc.update(extra.get("unc", {}))
    return params, unc
