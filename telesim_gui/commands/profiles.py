"""`telesim-gui robots`, `robot check` and `robot new`: the robot profiles."""

from __future__ import annotations

import json

from telesim_gui import __version__
from telesim_gui.commands.common import EXIT_OK, bad


def robots(_args) -> int:
    from telesim_gui.core.config.loader import parse_profile
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.registry import list_profiles

    rows = []
    for entry in list_profiles():
        for variant in (None, *entry.variants):
            label = entry.name if variant is None else f"{entry.name}:{variant}"
            try:
                prof = parse_profile(entry.path, variant)
                dof, model = str(prof.dof), prof.model.urdf
            except ProfileInvalid as exc:
                dof, model = "-", f"invalid: {len(exc.problems)} problem(s), see `telesim-gui robot check {label}`"
            origin = entry.origin + (" (overrides built-in)" if entry.shadows_builtin else "")
            rows.append((label, dof, model, f"{entry.path} [{origin}]"))
    header = ("NAME", "DOF", "MODEL", "FILE")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(3)]
    for row in [header, *rows]:
        print(f"{row[0]:{widths[0]}}  {row[1]:{widths[1]}}  {row[2]:{widths[2]}}  {row[3]}")
    return EXIT_OK


def robot(args) -> int:
    return robot_check(args) if args.robot_command == "check" else robot_new(args)


def robot_check(args) -> int:
    from telesim_gui.core.config.registry import variant_problems
    from telesim_gui.core.onboarding.check import check_profile, format_report

    report = check_profile(args.ref)
    in_variants = [str(p) for p in variant_problems(args.ref)]  # the whole file, in one pass
    if in_variants:
        report.valid = False
        report.problems += in_variants
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    if not report.valid:
        return bad(report.problems)
    if not args.json:
        print(format_report(report))
    return EXIT_OK


def robot_new(args) -> int:
    from telesim_gui.core import paths
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.yaml_io import dump_yaml
    from telesim_gui.core.onboarding.new_profile import new_profile

    try:
        draft = new_profile(args.urdf.expanduser(), args.tcp_link, args.base_link, args.name)
    except ProfileInvalid as exc:
        return bad(str(p) for p in exc.problems)
    except ValueError as exc:
        return bad([f"{args.urdf}: {exc}"])
    out = args.out or paths.user_robots_dir() / f"{draft['name']}.yaml"
    header = (f"# Drafted by telesim-gui {__version__} from {args.urdf.name}; check it with\n"
              f"#   telesim-gui robot check {out}\n")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(dump_yaml(draft, header), encoding="utf-8")
    except OSError as exc:
        return bad([f"{out}: cannot be written ({exc.strerror})"])
    print(f"wrote {out}")
    return EXIT_OK
