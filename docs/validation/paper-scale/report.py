#!/usr/bin/python3
"""Rebuilds the paper-scale tables (report.md) and figures (figures/*.png) from points/.

Each folder of points/ is one finished job as export_points.py copied it from poreflowd
(job.json, result.json, series.json). Nothing here runs the engine: the figures are drawn from
the committed documents, so a later run's points only need to be added to points/.
Needs Debian's python3-matplotlib. Usage: report.py [--points DIR] [--out DIR]
"""
import argparse
import glob
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

G_M_PER_S2 = 9.81
EQ2 = {"Theta": 0.057, "chi": 8.72, "xi": 1.35}  # the paper's Eq. 2
BLOCKS = 5  # block means of Q(t) after the warm-up, for Fr_m's standard error


def eq2(d_over_dp, mu_s, c=EQ2):
    return c["Theta"] * (d_over_dp - c["chi"] * mu_s - c["xi"])


def load_points(folder):
    points = []
    for d in sorted(glob.glob(os.path.join(folder, "*", "result.json"))):
        base = os.path.dirname(d)
        with open(d) as f:
            result = json.load(f)
        with open(os.path.join(base, "series.json")) as f:
            series = json.load(f)
        with open(os.path.join(base, "job.json")) as f:
            job = json.load(f)
        points.append({"name": os.path.basename(base), "result": result, "series": series, "job": job})
    return points


def axes(p):
    s = p["result"]["spec"]
    return s["D_over_dp"], s["mu_s"], s["e"], s["Lx_mm"], s["Lz_mm"], s["seeds"]["packing"]


def is_paper_setup(p):
    s = p["result"]["spec"]
    return (s["Lx_mm"], s["Ly_mm"], s["Lz_mm"], s["bed_height_mm"], s["e"], s["mu_r"]) == (6, 3, 20, 20, 0.6, 0.3)


def froude_scale(r):
    """Fr per kg/s: 1 / (S_P rho_p sqrt(g dp))."""
    s = r["spec"]
    return 1.0 / (s["Lx_mm"] * s["Ly_mm"] * 1e-6 * s["rho_p_kg_m3"] * math.sqrt(G_M_PER_S2 * r["dp_mm"] * 1e-3))


def block_froude(r, first_bin):
    """Fr over Q(t) from bin `first_bin` on, and its standard error from BLOCKS block means (bins
    of one block are correlated; blocks tens of ms apart much less so)."""
    after = r["exits"]["Q_kg_per_s"][first_bin:]
    n = len(after) // BLOCKS
    if n == 0:
        return None, None
    means = [sum(after[i * n:(i + 1) * n]) / n for i in range(BLOCKS)]
    m = sum(means) / BLOCKS
    sd = math.sqrt(sum((x - m) ** 2 for x in means) / (BLOCKS - 1))
    k = froude_scale(r)
    return m * k, sd / math.sqrt(BLOCKS) * k


def froude_of_flow(p):
    """The result's Fr_m (Q after its warm-up, min(0.1 s, T/5)) and its standard error."""
    r = p["result"]
    if r["flow_rate"]["Fr_m"] is None:
        return None, None
    first = int(math.ceil(r["flow_rate"]["warmup_s"] / r["exits"]["Q_bin_s"] - 1e-9))
    return r["flow_rate"]["Fr_m"], block_froude(r, first)[1]


def froude_late(p):
    """Fr over the window's second half: at the paper's scale the open plate's burst (the frame's
    lower pores emptying) outlasts the result's warm-up, so this is the steadier figure."""
    r = p["result"]
    if r["flow_rate"]["Fr_m"] is None:
        return None, None
    return block_froude(r, len(r["exits"]["Q_kg_per_s"]) // 2)


def late_drift(p):
    """Mean Q of the window's last quarter over its third quarter: 1 for a steady flow."""
    q = p["result"]["exits"]["Q_kg_per_s"]
    n = len(q) // 4
    third, last = sum(q[2 * n:3 * n]), sum(q[3 * n:4 * n])
    return last / third if n and third > 0 else None


def core_hours(p):
    pr = p["result"]["provenance"]
    threads = pr["threads"]
    fill_h = 0.0 if "fill_reused" in pr else pr["release_wall_s"] * threads / 3600
    flow_h = (pr["wall_s"] - pr["release_wall_s"]) * threads / 3600
    return fill_h, flow_h


def lstsq(rows, ys):
    """Ordinary least squares: coefficients and their covariance (residual variance scaled)."""
    k = len(rows[0])
    ata = [[sum(r[i] * r[j] for r in rows) for j in range(k)] for i in range(k)]
    aty = [sum(r[i] * y for r, y in zip(rows, ys)) for i in range(k)]
    inv = invert(ata)
    beta = [sum(inv[i][j] * aty[j] for j in range(k)) for i in range(k)]
    dof = len(ys) - k
    rss = sum((y - sum(b * x for b, x in zip(beta, r))) ** 2 for r, y in zip(rows, ys))
    s2 = rss / dof if dof > 0 else float("nan")
    return beta, [[s2 * v for v in row] for row in inv], dof


def invert(a):
    n = len(a)
    m = [row[:] + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(a)]
    for c in range(n):
        piv = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[piv] = m[piv], m[c]
        if abs(m[c][c]) < 1e-300:
            raise ValueError("singular design: the points do not fix the fit")
        f = m[c][c]
        m[c] = [v / f for v in m[c]]
        for r in range(n):
            if r != c:
                g = m[r][c]
                m[r] = [v - g * w for v, w in zip(m[r], m[c])]
    return [row[n:] for row in m]


def refit_eq2(points):
    """Fr = a + b D/dp + c mu_s over the points at D/dp >= 5.6 not decided clogged or intermittent
    (Fr over each window's second half): Theta = b, chi = -c/b, xi = -a/b (delta-method errors).
    With one mu_s only Theta and chi mu_s + xi = -a/b are fixed."""
    cont = [p for p in points if p["result"]["state"] in ("continuous", "undecided") and is_paper_setup(p)
            and axes(p)[0] >= 5.6 and froude_late(p)[0] is not None]
    xs = sorted({axes(p)[0] for p in cont})
    mus = sorted({axes(p)[1] for p in cont})
    if len(xs) < 2:
        return {"points": len(cont), "fit": None, "why": f"continuous points at {len(xs)} D/dp; two or more are needed"}
    ys = [froude_late(p)[0] for p in cont]
    if len(mus) >= 2 and len(cont) >= 4:
        beta, cov, dof = lstsq([[1.0, axes(p)[0], axes(p)[1]] for p in cont], ys)
        a, b, c = beta
        theta, chi, xi = b, -c / b, -a / b
        # gradients of (chi, xi) in (a, b, c)
        g_chi = [0.0, c / b ** 2, -1 / b]
        g_xi = [-1 / b, a / b ** 2, 0.0]
        se = lambda g: math.sqrt(sum(g[i] * cov[i][j] * g[j] for i in range(3) for j in range(3)))
        return {"points": len(cont), "dof": dof, "Theta": theta, "Theta_se": math.sqrt(cov[1][1]),
                "chi": chi, "chi_se": se(g_chi), "xi": xi, "xi_se": se(g_xi)}
    beta, cov, dof = lstsq([[1.0, axes(p)[0]] for p in cont], ys)
    a, b = beta
    g = [-1 / b, a / b ** 2]
    off_se = math.sqrt(sum(g[i] * cov[i][j] * g[j] for i in range(2) for j in range(2))) if dof > 0 else float("nan")
    return {"points": len(cont), "dof": dof, "Theta": b, "Theta_se": math.sqrt(cov[1][1]) if dof > 0 else float("nan"),
            "mu_s": mus, "chi_mu_plus_xi": -a / b, "chi_mu_plus_xi_se": off_se,
            "paper_chi_mu_plus_xi": [EQ2["chi"] * m + EQ2["xi"] for m in mus]}


def fmt(x, nd=3):
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "-"
    return f"{x:.{nd}g}" if isinstance(x, float) else str(x)


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


def flow_table(points):
    rows = []
    for p in points:
        ddp, mu, e, lx, lz, seed = axes(p)
        r = p["result"]
        fr, se = froude_of_flow(p)
        late, late_se = froude_late(p)
        ref = eq2(ddp, mu)
        rows.append([p["name"], ddp, mu, lz, seed, r["window"]["t_end_s"], r["exits"]["count"],
                     r["exits"]["reinsert_pending"], r["clogs"]["n_clogs"], r["state"], fr, se, late, late_se,
                     late_drift(p), ref,
                     late / ref if late is not None and ref > 0 else None, r["flow_rate"]["bed_phi"],
                     r["near_outlet"]["phi"]])
    return table(["point", "D/dp", "mu_s", "Lz [mm]", "seed", "window [s]", "exits", "awaiting re-insertion", "clogs",
                  "state",
                  "Fr_m (result)", "s.e.", "Fr, 2nd half", "s.e.", "Q last/3rd quarter", "Eq. 2",
                  "Fr 2nd half / Eq. 2", "bed phi", "phi within 2D of the outlet"], rows)


def state_table(points):
    rows = []
    for p in points:
        ddp, mu, e, lx, lz, seed = axes(p)
        c = p["result"]["clogs"]
        ci = c["alpha_ci"]
        rows.append([p["name"], ddp, mu, lz, seed, p["result"]["window"]["t_end_s"], p["result"]["window"]["ended_by"],
                     c["n_exits"], c["n_clogs"], c["n_tail"], c["alpha"], f"[{fmt(ci[0])}, {fmt(ci[1])}]" if ci else "-",
                     c["mean_avalanche_size"], p["result"]["state"]])
    return table(["point", "D/dp", "mu_s", "Lz [mm]", "seed", "window [s]", "ended by", "exits", "clogs", "tail",
                  "alpha", "alpha 95% CI", "<s>", "state"], rows)


def cost_table(points):
    rows = []
    for p in points:
        r = p["result"]
        fill = r.get("fill", {})
        fill_h, flow_h = core_hours(p)
        window = r["window"]["t_end_s"]
        rows.append([p["name"], r["particles"], fill.get("fill_steps"), fill.get("settle_steps"), fill_h, flow_h,
                     flow_h / window if window > 0 else None, r["provenance"]["particle_steps_per_s"],
                     r["provenance"]["threads"], "yes" if "fill_reused" in r["provenance"] else "no"])
    return table(["point", "spheres", "growth steps", "settle steps", "fill core-h", "flow core-h",
                  "flow core-h per simulated s", "particle-steps/s", "threads", "fill reused"], rows)


def fit_lines(fit):
    if fit["fit"] is None if "fit" in fit else False:
        return f"No refit: {fit['why']} ({fit['points']} continuous points of the paper's setup)."
    if "chi" in fit:
        return (f"Refit over {fit['points']} continuous points ({fit['dof']} degrees of freedom): "
                f"Theta {fit['Theta']:.4f} +- {fit['Theta_se']:.4f}, chi {fit['chi']:.2f} +- {fit['chi_se']:.2f}, "
                f"xi {fit['xi']:.2f} +- {fit['xi_se']:.2f}; the paper's 0.057, 8.72, 1.35.")
    return (f"Refit over {fit['points']} continuous points at mu_s {fit['mu_s']} ({fit['dof']} degrees of freedom): "
            f"Theta {fit['Theta']:.4f} +- {fmt(fit['Theta_se'])}, chi mu_s + xi {fit['chi_mu_plus_xi']:.2f} "
            f"+- {fmt(fit['chi_mu_plus_xi_se'])}; the paper's 0.057 and {fit['paper_chi_mu_plus_xi']}.")


def figure_froude(points, fit, out):
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    xs = [3 + 0.1 * i for i in range(61)]
    for mu, col in ((0.2, "C0"), (0.3, "C1"), (0.4, "C2")):
        a.plot(xs, [max(eq2(x, mu), 0) for x in xs], "--", color=col, lw=1, label=f"Eq. 2, mu_s {mu}")
        pts = [p for p in points if is_paper_setup(p) and axes(p)[1] == mu]
        for p in pts:
            fr, se = froude_late(p)
            mark = "x" if p["result"]["state"] in ("clogged", "intermittent") else "o"
            a.errorbar([axes(p)[0]], [fr], yerr=[se or 0], fmt=mark, color=col)
    if fit.get("Theta") is not None and "chi" in fit:
        for mu, col in ((0.2, "C0"), (0.3, "C1"), (0.4, "C2")):
            c = {"Theta": fit["Theta"], "chi": fit["chi"], "xi": fit["xi"]}
            a.plot(xs, [max(eq2(x, mu, c), 0) for x in xs], "-", color=col, lw=1)
    a.set_xlabel("D/dp")
    a.set_ylabel("Fr_m")
    a.set_title("Lz 20 mm, Fr over each window's 2nd half (x: clogged or intermittent)")
    a.legend(fontsize=7)
    at56 = sorted((axes(p)[4], p) for p in points if axes(p)[0] == 5.6 and axes(p)[1] == 0.3)
    for lz, p in at56:
        fr, se = froude_late(p)
        b.errorbar([lz], [fr], yerr=[se or 0], fmt="o", color="C1")
    b.axhline(eq2(5.6, 0.3), ls="--", color="k", lw=1, label="Eq. 2 (0.093)")
    b.set_xlabel("frame height Lz [mm] (bed 20 mm)")
    b.set_ylabel("Fr over the 2nd half, D/dp 5.6, mu_s 0.3")
    b.set_xlim(0, 22)
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "froude.png"), dpi=90)
    plt.close(fig)


def figure_flow(points, out):
    fig, a = plt.subplots(figsize=(6, 4))
    for p in points:
        r = p["result"]
        fr = r["flow_rate"]
        if fr["Fr_m"] is None or not fr["Q_m_kg_per_s"]:
            continue
        scale = fr["Fr_m"] / fr["Q_m_kg_per_s"]
        q = r["exits"]["Q_kg_per_s"]
        t = [(i + 0.5) * r["exits"]["Q_bin_s"] for i in range(len(q))]
        a.plot(t, [v * scale for v in q], lw=1, label=p["name"])
    a.set_xlabel("time after the release [s]")
    a.set_ylabel("Q / (S_P rho_p sqrt(g dp))")
    a.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "flow.png"), dpi=90)
    plt.close(fig)


def figure_clogs(points, out):
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(14, 4))
    for p in points:
        cl = p["result"]["clogs"]
        if cl["n_clogs"] < 5:
            continue
        sizes = cl["avalanche_sizes"]
        if len(sizes) >= 5:
            mean = sum(sizes) / len(sizes)
            xs = sorted(s / mean for s in sizes)
            a.semilogy(xs, [1 - i / len(xs) for i in range(len(xs))], ".", ms=3, label=p["name"])
        taus = sorted(cl["clog_durations_s"] + ([cl["censored_clog_s"]] if cl["censored_clog_s"] else []))
        ccdf = [1 - i / len(taus) for i in range(len(taus))]
        line, = b.loglog(taus, ccdf, ".", ms=3, label=p["name"])
        if cl["alpha"] is not None:
            xmin = cl["x_min_s"]
            frac = cl["n_tail"] / len(taus)
            ts = [xmin * (taus[-1] / xmin) ** (i / 20) for i in range(21)]
            b.loglog(ts, [frac * (t / xmin) ** -cl["alpha"] for t in ts], "-", color=line.get_color(), lw=1)
        ke = p["result"].get("ke_after_clog", [])
        if ke:
            c.semilogy([k["lag_s"] for k in ke], [max(k["mean_ke_ratio"], 1e-12) for k in ke], "-", label=p["name"])
    xs = [0.1 * i for i in range(60)]
    a.semilogy(xs, [math.exp(-x) for x in xs], "k--", lw=1, label="exp(-s/<s>)")
    a.set_xlabel("s / <s>")
    a.set_ylabel("P(S/<S> > s/<s>)")
    b.set_xlabel("clog lifetime tau [s]")
    b.set_ylabel("P(T > tau)  (lines: fitted tails)")
    c.set_xlabel("time after a blockage [s]")
    c.set_ylabel("<E_k> / <E_k0>")
    for ax in (a, b, c):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "clogs.png"), dpi=90)
    plt.close(fig)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", default=os.path.join(here, "points"))
    ap.add_argument("--out", default=here)
    a = ap.parse_args()
    points = load_points(a.points)
    figures = os.path.join(a.out, "figures")
    os.makedirs(figures, exist_ok=True)
    fit = refit_eq2(points)
    figure_froude(points, fit, figures)
    figure_flow(points, figures)
    figure_clogs(points, figures)
    text = ["# Paper-scale points (rebuilt by report.py from points/; do not edit)", "",
            "## Flow rate and Fr_m", "", flow_table(points), "",
            "Fr_m (result): Q after the result's warm-up, min(0.1 s, T/5). Fr, 2nd half: Q over the window's second",
            "half, where the open plate's first burst has passed. Standard errors from five block means of Q(t).",
            "Eq. 2 with the paper's constants.", "",
            "## Eq. 2 refitted", "", fit_lines(fit), "",
            "## Clog statistics and states", "", state_table(points), "",
            "## Cost", "", cost_table(points), "",
            "Core-hours are wall seconds times the job's threads: the fill to the release (none when a kept fill",
            "was reused), the flow after it.", "",
            "Figures: figures/froude.png, figures/flow.png, figures/clogs.png.", ""]
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write("\n".join(text))
    print(f"report.py: {len(points)} points -> {os.path.relpath(os.path.join(a.out, 'report.md'))}, figures/")


if __name__ == "__main__":
    main()
