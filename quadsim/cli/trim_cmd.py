"""``quadsim trim-turn``: a gait file whose turn_scale makes a measured robot turn as commanded."""
from __future__ import annotations

import sys


from quadsim.cli.common import add_variant_args, check_output_file, gait_params


def register(sub) -> None:
    p = sub.add_parser("trim-turn", help="trim a gait's turn_scale to the yaw a robot was measured to make")
    add_variant_args(p, variants_file=True, what="gait variant the robot ran")
    p.add_argument("--commanded-deg", type=float, required=True, dest="commanded_deg",
                   help="the turn commanded (deg, positive = left), e.g. 360")
    p.add_argument("--measured-deg", type=float, required=True, dest="measured_deg",
                   help="the yaw the robot made for it (deg, same sense), e.g. 348.5")
    p.add_argument("--out", metavar="FILE", required=True,
                   help="trimmed gait file to write, for `quadsim firmware regen --params FILE`")
    p.set_defaults(func=run)


def run(args) -> int:
    from quadsim.gait.trim import trimmed_gait_file
    from quadsim.common.fileio import write_atomic
    from quadsim.gait.variants import variant_label

    check_output_file(args.out, "--out")
    source = variant_label(args.variant, args.params) if args.variants is None else f"{args.variant} of {args.variants}"
    text, scale = trimmed_gait_file(gait_params(args), source, args.commanded_deg, args.measured_deg)
    write_atomic(args.out, text)
    print(f"wrote {args.out}: turn_scale {scale:g}", file=sys.stderr)
    return 0
