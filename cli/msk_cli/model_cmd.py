"""``msk model``: the model's facts, its initial squat, its strength, its export."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from msk_cli import export_cmd, output, runtime
from msk_cli.parents import Parents
from msk_cli.parser import Commands


def register(commands: Commands, parents: Parents) -> None:
    """Add ``msk model info|equilibrium|strength|export``."""
    model = commands.add_parser("model", help="the musculoskeletal model").add_subparsers(
        dest="what", required=True)
    info = model.add_parser("info", parents=[parents.json],
                            help="bodies, dofs, muscles, states, mass, names")
    info.set_defaults(func=cmd_model_info)
    eq = model.add_parser("equilibrium", parents=[parents.json],
                          help="the initial squat (Table IV, eqs. 12-14)")
    eq.set_defaults(func=cmd_model_equilibrium)
    st = model.add_parser("strength", parents=[parents.json],
                          help="maximum isometric joint torque against angle "
                               "(the Appendix protocols)")
    st.add_argument("--out", default=None,
                    help="directory for strength.png (model, gait2392, young men) and "
                         "strength.json")
    st.set_defaults(func=cmd_model_strength)
    export_cmd.add_export_parser(model, parents)


def cmd_model_info(args: argparse.Namespace) -> int:
    output.emit(runtime.model(args).info(), args.json)
    return 0


def cmd_model_equilibrium(args: argparse.Namespace) -> int:
    from msk_model.kinematics import com_height
    from msk_model.posture import TABLE_IV, equilibrium, standing_com_height

    model = runtime.model(args)
    eq = equilibrium(model)
    q = model.to_paper_units(eq.qpos)
    out = {
        "q": [float(x) for x in q],
        "coordinates": model.coordinates,
        "units": "m for q1-q3, degrees otherwise",
        "activations": {n: float(a) for n, a in zip(model.muscle_names, eq.activations,
                                                     strict=True)},
        "forces": {n: float(f) for n, f in zip(model.muscle_names, eq.forces, strict=True)},
        "residual": eq.residual,
        "residual_units": "max |M qacc| over the 23 dofs, N or N m",
        "pose_cost_eq12": eq.pose_cost,
        "table_iv": {c: TABLE_IV[c[:-2] if c[-2:] in ("_r", "_l") else c]
                     for c in model.coordinates},
        "com_height_m": com_height(model, eq.qpos),
        "standing_com_height_m": standing_com_height(model),
    }
    if args.json:
        output.emit(out, True)
    else:
        show_equilibrium(out)
    return 0


def show_equilibrium(out: dict[str, Any]) -> None:
    """The squat as three tables: coordinates against Table IV, muscles, the rest."""
    coords = out["coordinates"]
    output.table(["coordinate", "q", "unit", "Table IV"],
                 [[c, q, "m" if i < 3 else "deg", out["table_iv"][c]]
                  for i, (c, q) in enumerate(zip(coords, out["q"], strict=True))],
                 title="posture (Table IV)")
    output.table(["muscle", "activation", "force (N)"],
                 [[m, a, out["forces"][m]] for m, a in out["activations"].items()],
                 title="muscles")
    output.render({"residual": out["residual"], "residual_units": out["residual_units"],
                   "pose_cost_eq12": out["pose_cost_eq12"],
                   "com_height_m": out["com_height_m"],
                   "standing_com_height_m": out["standing_com_height_m"]})


def cmd_model_strength(args: argparse.Namespace) -> int:
    from msk_model.strength import isometric_strength
    from msk_services.strength import summary, write_figure

    model = runtime.model(args)
    curves = isometric_strength(model)
    out = summary(curves, model.mass)
    if args.out:
        outdir = Path(args.out)
        outdir.mkdir(parents=True, exist_ok=True)
        write_figure(curves, outdir / "strength.png", mass_kg=model.mass)
        (outdir / "strength.json").write_text(json.dumps(out, indent=1))
    if args.json:
        print(json.dumps(out))
        return 0
    show_strength(out)
    return 0


def show_strength(out: dict[str, Any]) -> None:
    """Each direction's peak beside gait2392's and the young men's norm."""
    n = output.number

    def at(ref: dict[str, Any] | None, sd: bool = False) -> str:
        if not ref:
            return "-"
        spread = f" +- {n(ref['sd_nm'])}" if sd else ""
        return f"{n(ref['torque_nm'])}{spread} @ {n(ref['angle_deg'])}"

    rows = [[name, at(p), at(out["reference"][name].get("gait2392")),
             at(out["reference"][name].get("young_males"), sd=True)]
            for name, p in out["peaks"].items()]
    output.table(["direction", "model", "gait2392", "young men +- SD"], rows,
                 title="peak isometric torque, N m @ deg")
    print(f"antagonists at a = {out['antagonist_activation']}; {out['includes']}")
