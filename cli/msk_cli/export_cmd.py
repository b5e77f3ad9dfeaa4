"""``msk model export``: the model as an OpenSim 4 model or a standalone MJCF file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from msk_cli.parents import Parents
from msk_cli.parser import Commands

FORMATS = ("osim", "mjcf")


def add_export_parser(model_commands: Commands, parents: Parents) -> None:
    """Add ``export`` to the ``msk model`` subcommands."""
    ex = model_commands.add_parser(
        "export", parents=[parents.json],
        help="write the model for OpenSim (.osim) or MuJoCo alone (MJCF)")
    ex.add_argument("--format", required=True, choices=FORMATS,
                    help="osim: an OpenSim 4 model; mjcf: a standalone MuJoCo model")
    ex.add_argument("--out", required=True, help="file to write (e.g. model.osim, model.xml)")
    ex.add_argument("--spec", default=None,
                    help="problem spec whose model options to export (default: the paper's)")
    ex.set_defaults(func=cmd_model_export)


def cmd_model_export(args: argparse.Namespace) -> int:
    """Write the export and say what was written."""
    from msk_model import ModelError, ModelOptions, load_model
    from msk_model.export import export_model
    from msk_services.spec import load_spec

    options = load_spec(Path(args.spec)).model.options() if args.spec else ModelOptions()
    model = load_model(options)
    out = Path(args.out)
    if out.is_dir():
        raise ModelError(f"--out {out} is a directory; name a file")
    text = export_model(model, args.format)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
    except OSError as exc:
        raise ModelError(f"--out {out}: {exc.strerror or exc}") from None
    summary = {"format": args.format, "out": str(out), "bytes": len(text.encode()),
               "bodies": 10, "coordinates": len(model.coordinates),
               "muscles": model.nmuscle, "mass_kg": round(model.mass, 4)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {out} ({args.format}, {summary['bytes']} bytes): 10 bodies, "
              f"{summary['coordinates']} coordinates, {model.nmuscle} muscles, "
              f"{model.mass:.3f} kg")
    return 0
