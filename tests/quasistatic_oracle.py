"""A dynamics-free running-in (gait kinematics, solved pressure, adaptive updates): an
oracle the tests run beside the real schedule, not a user-facing path."""

from hipdyn.wear.stability import TARGET_AMPLIFICATION, WearUpdater


def quasistatic_running_in(case, gait, horizon_Mc: float, upper_Mc: float = 0.5,
                           samples: int = 250, cells: int = 48, solve_every: int = 1,
                           adaptive: bool = True, scale: float = 1.0,
                           surfaces: tuple | None = None) -> list[dict]:
    """A dynamics-free running-in: gait kinematics, solved pressure, adaptive updates.

    The kinematics come straight from the gait (load direction, |load|, ė = 0:
    :meth:`hipdyn.wear.solved.CycleKinematics.quasistatic`).  ``scale``
    multiplies every interval (0.5 halves ΔN: the convergence check).  ``surfaces``:
    (head, cup) to wear (default: fresh unworn ones).  Returns one
    dict per update (Mc at its end, ΔN, amplification, linear and volumetric rates
    of both surfaces, contact radius and peak pressure at the peak load).
    """
    from hipdyn.wear.solved import CycleKinematics, SolvedWear
    from hipdyn.wear.surface import surfaces_for

    head, cup = surfaces if surfaces is not None else surfaces_for(case)
    kin = CycleKinematics.quasistatic(gait, samples, case.geometry.radial_clearance_m)
    peak = float(kin.force_N.max())
    solver = SolvedWear(case, head, cup, cells=cells, solve_every=solve_every,
                        peak_force_N=peak)
    updater = WearUpdater(case, head, cup, horizon_Mc, upper_Mc, adaptive, peak)
    updater.schedule.target_amplification = 1.0 - scale * (1.0 - TARGET_AMPLIFICATION)
    updater.schedule.rate_tolerance *= scale
    work = kin.archard_work_Nm(case.geometry.head_radius_m)
    out, mc = [], 0.0
    while mc < horizon_Mc - 1e-12:
        cw = solver.cycle(kin)
        inc_head, inc_cup = updater.filtered(cw.head_dh_m, cw.cup_dh_m)
        plan = updater.plan(mc, cw.stats["max_node_sliding_m"], float(inc_cup.max()))
        if not out:
            plan.interval_Mc = min(plan.interval_Mc * scale, horizon_Mc) if scale != 1 \
                else plan.interval_Mc
            updater.schedule._last_Mc = plan.interval_Mc
        out.append({
            "Mc_start": mc, "interval_Mc": plan.interval_Mc,
            "amplification": plan.amplification, "reason": plan.reason,
            "linear_rate_cup_um_per_Mc": float(inc_cup.max()) * 1e12,
            "linear_rate_head_um_per_Mc": float(inc_head.max()) * 1e12,
            "volumetric_rate_cup_mm3_per_Mc": float(inc_cup @ cup.areas_m2) * 1e15,
            "volumetric_rate_head_mm3_per_Mc": float(inc_head @ head.areas_m2) * 1e15,
            "archard_rate_mm3_per_Mc": updater.k * work * 1e15,
            "contact_radius_mm": cw.stats["contact_radius_at_peak_m"] * 1e3,
            "peak_pressure_MPa": cw.stats["peak_pressure_Pa"] * 1e-6,
            "solve_ms_per_call": cw.stats["solve_ms_per_call"], "solves": cw.stats["solves"],
        })
        updater.apply(inc_head, inc_cup, plan.interval_Mc)
        mc += plan.interval_Mc
        out[-1]["Mc"] = mc
        out[-1]["linear_wear_cup_um"] = cup.linear_m * 1e6
        out[-1]["linear_wear_head_um"] = head.linear_m * 1e6
        out[-1]["volumetric_wear_total_mm3"] = (cup.volume_m3 + head.volume_m3) * 1e9
    return out
