"""Wall time of a 0.3 s forward simulation: OpenSim gait2392 against this model.

OpenSim: gait2392_thelen2003muscle.osim (23 dof, 92 Thelen 2003 muscles, no ground
contact), every actuator's control held at a constant (0.1) by a PrescribedController,
default pose, muscles equilibrated, ``opensim.Manager`` with its default integrator and
accuracy (Runge-Kutta-Merson, variable step), visualizer off. Timed twice: the
integration alone (Manager set-up and ``integrate``), and everything from loading the
file. Ours: ``msk_model.simulate.simulate`` (compiled semi-implicit Euler, default
timestep) for the same 0.3 s, from the static squat with constant excitations (the
equilibrium activations, so the muscles work against body weight), lift-off detection
off. The two models differ (OpenSim's falls freely, ours stands on ground springs); the
figure compares what one 0.3 s simulation costs.

Run: ``PYTHONPATH=model .venv/bin/python benchmarks/opensim_forward.py [--json]``.
Skips (exit 0, with a message) when ``opensim`` or the .osim file is missing.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

DEFAULT_OSIM = Path("/work/shared/reference/opensim/gait2392_thelen2003muscle.osim")
T_END = 0.3


def run_opensim(osim_path: Path, t_end: float = T_END, control: float = 0.1,
                repeats: int = 1) -> dict[str, Any]:
    """Time ``t_end`` seconds of OpenSim forward dynamics; best of ``repeats``."""
    import opensim as osim

    try:  # keep OpenSim from writing opensim.log into the working directory
        osim.Logger.removeFileSink()
        osim.Logger.setLevelString("error")
    except AttributeError:  # pragma: no cover - older bindings
        pass
    best_sim, best_total = np.inf, np.inf
    out: dict[str, Any] = {}
    for _ in range(repeats):
        t_load = time.perf_counter()
        model = osim.Model(str(osim_path))
        model.setUseVisualizer(False)
        ctrl = osim.PrescribedController()
        acts = model.getActuators()
        for i in range(acts.getSize()):
            ctrl.addActuator(acts.get(i))
            ctrl.prescribeControlForActuator(acts.get(i).getName(), osim.Constant(control))
        model.addController(ctrl)
        state = model.initSystem()
        model.equilibrateMuscles(state)
        t_sim = time.perf_counter()
        manager = osim.Manager(model)
        state.setTime(0.0)
        manager.initialize(state)
        final = manager.integrate(t_end)
        t_done = time.perf_counter()
        best_sim = min(best_sim, t_done - t_sim)
        best_total = min(best_total, t_done - t_load)
        methods = {getattr(osim.Manager, n): n.split("_", 1)[1] for n in dir(osim.Manager)
                   if n.startswith("IntegratorMethod_")}
        out = {"opensim_t_final": float(final.getTime()),
               "opensim_integrator": methods.get(manager.getIntegratorMethod(), "?"),
               "opensim_steps": int(manager.getStateStorage().getSize()) - 1,
               "opensim_nstates": int(model.getNumStateVariables()),
               "opensim_ncoord": int(model.getNumCoordinates()),
               "opensim_nmuscle": int(model.getMuscles().getSize()),
               "opensim_version": str(osim.GetVersion())}
    return {"opensim_0p3s_s": float(best_sim), "opensim_0p3s_with_load_s": float(best_total),
            **out}


def run_msk(t_end: float = T_END, repeats: int = 5) -> dict[str, Any]:
    """Time ``t_end`` seconds of our simulation; best of ``repeats`` (model and
    equilibrium built once, outside the timing, and separately timed)."""
    from msk_model.model import load_model
    from msk_model.posture import equilibrium
    from msk_model.simulate import Excitations, simulate

    t0 = time.perf_counter()
    model = load_model()
    eq = equilibrium(model)
    setup = time.perf_counter() - t0
    exc = Excitations.constant(eq.activations)
    best = np.inf
    tr = None
    for _ in range(repeats):
        t = time.perf_counter()
        tr = simulate(model, exc, eq.state, t_end=t_end, record_every=0,
                      liftoff_min_t=2.0 * t_end)
        best = min(best, time.perf_counter() - t)
    assert tr is not None
    return {"msk_0p3s_s": float(best), "msk_setup_s": float(setup),
            "msk_steps": int(tr.result.steps), "msk_dt": float(model.mj.opt.timestep),
            "msk_status": tr.result.message}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--osim", type=Path, default=DEFAULT_OSIM, help="OpenSim model file")
    ap.add_argument("--json", action="store_true", help="print JSON")
    ap.add_argument("--t-end", type=float, default=T_END)
    ap.add_argument("--repeats", type=int, default=1, help="OpenSim repeats (best of)")
    args = ap.parse_args(argv)
    skip = None
    try:
        import opensim  # noqa: F401
    except ImportError:
        skip = "opensim is not installed (pip install opensim, or the 'validation' extra)"
    if skip is None and not args.osim.is_file():
        skip = f"OpenSim model not found: {args.osim} (pass --osim PATH)"
    if skip is not None:
        print(json.dumps({"skipped": skip}) if args.json else f"SKIPPED: {skip}")
        return 0
    res: dict[str, Any] = {"t_end_s": args.t_end, "osim": str(args.osim),
                           "cpu_count": os.cpu_count()}
    res.update(run_opensim(args.osim, args.t_end, repeats=args.repeats))
    res.update(run_msk(args.t_end))
    res["speedup"] = res["opensim_0p3s_s"] / res["msk_0p3s_s"]
    res["speedup_with_load"] = (res["opensim_0p3s_with_load_s"]
                                / (res["msk_0p3s_s"] + res["msk_setup_s"]))
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        print(f"OpenSim {res['opensim_version']} gait2392 ({res['opensim_nmuscle']} muscles, "
              f"{res['opensim_nstates']} states), {args.t_end} s: "
              f"{res['opensim_0p3s_s']:.3f} s integrating ({res['opensim_integrator']}, "
              f"{res['opensim_steps']} steps), "
              f"{res['opensim_0p3s_with_load_s']:.3f} s with load and initSystem")
        print(f"msk ({res['msk_steps']} steps of {res['msk_dt']:g} s; {res['msk_status']}): "
              f"{res['msk_0p3s_s'] * 1e3:.1f} ms; model build + equilibrium "
              f"{res['msk_setup_s']:.2f} s")
        print(f"speedup {res['speedup']:.0f}x (integration only), "
              f"{res['speedup_with_load']:.1f}x including set-up")
    return 0


if __name__ == "__main__":
    sys.exit(main())
