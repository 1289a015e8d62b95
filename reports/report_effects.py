"""The report's "Effect and motion-blur costs" section, drawn from DIR/results/effects.json
(written by the effect stage of `accelbench report`, apps/report_effects.cpp).

JSON keys:
  effects: {accel, threads, width, height, repeat, rows: [{scene, file, variant, effect,
            on: {rays, ray_classes, seconds, spp, effects}, off: {...}, extra_rays, ray_ratio,
            extra_seconds, time_ratio}]}
  motion:  {scene: {description, primitives, rays_per_class, variants: [{name,
            moving_primitives, box_area, bound_inflation}]}, threads, repetitions, min_time,
            rows: [{accel, exact, variant, ray_class, rays, bound_inflation, sah_cost,
            refs_per_prim, build_seconds, tests_per_ray, steps_per_ray, tests_ratio, seconds,
            rays_per_second, throughput_ratio}], unsupported: [{accel, reason}]}

Every table cell is a JSON value passed through fmt(); nothing is recomputed here.
"""

import json
import os

from report_data import NOT_MEASURED, fmt, stage_skipped

import report_plots as plots

EFFECT_COLUMNS = ["Scene", "Effect", "Rays on", "Rays off", "Extra rays", "Ray ratio",
                  "Seconds on", "Seconds off", "Extra seconds", "Time ratio"]
MOTION_COLUMNS = ["Accelerator", "Scene variant", "Ray class", "Rays", "Bound inflation",
                  "SAH cost", "Refs/prim", "Tests/ray", "Tests ratio", "Rays/s",
                  "Throughput ratio", "Seconds"]


def effect_rows(eff):
    rows = []
    for r in eff.get("rows") or []:
        on, off = r.get("on") or {}, r.get("off") or {}
        rows.append([r.get("scene"), r.get("effect"), on.get("rays"), off.get("rays"),
                     r.get("extra_rays"), r.get("ray_ratio"), on.get("seconds"),
                     off.get("seconds"), r.get("extra_seconds"), r.get("time_ratio")])
    return rows


def motion_rows(mot):
    return [[r.get("accel"), r.get("variant"), r.get("ray_class"), r.get("rays"),
             r.get("bound_inflation"), r.get("sah_cost"), r.get("refs_per_prim"),
             r.get("tests_per_ray"), r.get("tests_ratio"), r.get("rays_per_second"),
             r.get("throughput_ratio"), r.get("seconds")] for r in mot.get("rows") or []]


def add_section(doc, data, plot_path):
    """Append the section; `data` is the parsed JSON or None."""
    doc.heading(1, "Effect and motion-blur costs")
    if data is None:
        doc.para(NOT_MEASURED + ": no results/effects.json in the result directory.")
        return
    if not isinstance(data, dict):
        doc.para("results/effects.json is not a JSON object; not shown.")
        return
    eff = data.get("effects") if isinstance(data.get("effects"), dict) else {}
    mot = data.get("motion") if isinstance(data.get("motion"), dict) else {}

    doc.heading(2, "Cost of each effect")
    if data.get("scenes"):
        doc.para("Measured on the report's own scenes only: " + "; ".join(
            "%s (effects: %s%s%s)" % (s.get("scene"),
                                      ", ".join(s.get("effects") or []) or "none",
                                      "" if s.get("distributed") else "; none distributed",
                                      ", moving" if s.get("moving") else "")
            for s in data["scenes"] if isinstance(s, dict)) + ".")
    if not eff and data.get("skipped_effects"):
        doc.para(NOT_MEASURED + ": " + str(data["skipped_effects"]) + ".")
    else:
        effect_part(doc, eff, plot_path)
    doc.heading(2, "Motion blur per accelerator")
    if not mot and data.get("skipped_motion"):
        doc.para(NOT_MEASURED + ": " + str(data["skipped_motion"]) + ".")
    else:
        motion_part(doc, mot, plot_path)


def effect_part(doc, eff, plot_path):
    doc.para("Each scene rendered by %s with %s thread(s) at %sx%s (fastest of %s renders each, on "
             "and off interleaved) with "
             "every effect it calls for ('on') and with one effect forced off ('off', the "
             "semantics of `render --disable-effect`). Rays count every ray class; extra rays "
             "= on - off, ray ratio = on / off, time ratio = seconds on / seconds off (wall "
             "time of the whole render, same run)." %
             (fmt(eff.get("accel")), fmt(eff.get("threads")), fmt(eff.get("width")),
              fmt(eff.get("height")), fmt(eff.get("repeat"))))
    variants = sorted({"%s: %s" % (r.get("scene"), r.get("variant"))
                       for r in eff.get("rows") or [] if r.get("variant")})
    if variants:
        doc.para("Scenes edited in memory: " + "; ".join(variants) + ".")
    rows = effect_rows(eff)
    if rows:
        doc.table("effects", EFFECT_COLUMNS, [[fmt(v) for v in r] for r in rows])
        groups = ["%s %s" % (r[0], r[1]) for r in rows]
        path, rel = plot_path("effects-cost")
        plots.grouped_bars(path, "Cost of each effect (on / off, same scene and run)", groups,
                           {"ray ratio": [r[5] for r in rows],
                            "time ratio": [r[9] for r in rows]},
                           "on / off", reference=1.0, logy=True,
                           missing_label=lambda a, i: NOT_MEASURED)
        doc.image(rel, "Ray and time ratio of each effect, effect on over forced off "
                       "(dashed line = no cost). Where the time ratio stays below the ray "
                       "ratio, the extra rays are cheaper than the average ray (often "
                       "coherent shadow rays); above it, they are costlier.")
    else:
        doc.para(NOT_MEASURED + ": no effect rows.")


def motion_part(doc, mot, plot_path):
    sc = mot.get("scene") if isinstance(mot.get("scene"), dict) else {}
    doc.para("Scene: %s; %s primitives. Each accelerator is built over the static scene and "
             "over the moving variants (same primitives, bounds over the whole shutter) and "
             "traces the same %s rays per class (closest hit; their times are stratified over "
             "the shutter) with %s thread, fastest of %s interleaved repetitions. Bound "
             "inflation = sum of primitive box surface areas of the variant / of the static "
             "scene (the PrimitiveSet's bounds, the same for every accelerator; Embree builds "
             "its own motion structure). Tests ratio and throughput ratio are the variant's "
             "over the static scene's, same accelerator, same rays, same run. O(N) "
             "accelerators trace fewer rays (the Rays column). Baselines (Embree) count only "
             "the tests of their user geometry (the spheres), not of their built-in triangles, "
             "so their tests per ray are not comparable with ours." %
             (fmt(sc.get("description")), fmt(sc.get("primitives")),
              fmt(sc.get("rays_per_class")), fmt(mot.get("threads")),
              fmt(mot.get("repetitions"))))
    mrows = motion_rows(mot)
    if mrows:
        doc.table("motion", MOTION_COLUMNS, [[fmt(v) for v in r] for r in mrows])
        # Throughput ratio per accelerator, one bar per (variant, class) that moves.
        groups = []
        for r in mrows:
            if r[1] != "static" and r[0] not in groups:
                groups.append(r[0])
        series = {}
        for r in mrows:
            if r[1] == "static":
                continue
            series.setdefault("%s %s" % (r[1], r[2]), {})[r[0]] = r[10]
        series = {k: [v.get(g) for g in groups] for k, v in series.items()}
        if groups:
            path, rel = plot_path("motion-throughput")
            plots.grouped_bars(path, "Motion blur: throughput against the static scene",
                               groups, series, "rays/s moving / rays/s static", reference=1.0,
                               logy=True, missing_label=lambda a, i: NOT_MEASURED)
            doc.image(rel, "Throughput of the moving variants relative to the static scene "
                           "per accelerator (dashed line = static): how much each structure "
                           "loses to the bound inflation of moving primitives.")
    else:
        doc.para(NOT_MEASURED + ": no motion-blur rows.")
    uns = mot.get("unsupported") or []
    if uns:
        doc.items(["%s: %s" % (u.get("accel"), u.get("reason")) for u in uns])


def section(doc, data, plot_path):
    """The make_report hook: read DATA.root/results/effects.json (absent: said so; unreadable:
    listed in data.problems) and append the section."""
    p = os.path.join(data.root, "results", "effects.json")
    eff = None
    if os.path.exists(p):
        try:
            with open(p, encoding="utf-8") as f:
                eff = json.load(f)
        except (OSError, ValueError) as e:
            data.problems.append("%s (%s)" % (p, e))
    if eff is None and stage_skipped(data, 'effect and motion-blur costs'):
        return
    add_section(doc, eff, plot_path)
