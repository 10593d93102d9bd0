#!/usr/bin/env python3
"""The inverse question of issue 11: which cycle-life curve would the thesis's own paper-2 lives
imply? Fits the two-parameter family n(DOD) = a * DOD^-b (cycles to end of life; tabulated on
DOD 0.2-1 by 0.05 like the default curve, its throughput held below 0.2) to the four lives of
paper 2 (sedan-lfp on the commute: ddp 2297, sr at paper 2's setting 1874, cdcs 1602, unmanaged
1365 days), by Nelder-Mead on the squared log residuals, then predicts paper 3's lives (hwfet-161:
ddp 2000, sr at paper 3's setting 1824, cdcs 1667) with the fitted curve, out of sample.

This is a labelled sensitivity, never a default: the fitted curve is compiled into the binary as
the named alternative "fit-thesis-paper2" (core/wear_curves.c, from the constants this prints).

Unbounded, the fit runs off along a ridge towards ever steeper curves (b -> 5 and beyond, a full-
depth cycle life of a few dozen cycles) whose cost is flat within the optimiser's grid noise; the
exponent is therefore bounded, b <= --b-max (default 3: a full-depth life of some hundreds of
cycles, still far below any LFP source), and the bound is reported.

Usage: python3 tools/fit_cycle_life.py [--bin build/phevlife] [--threads 2]
                                        [--dp decision_s=400,soc_points=51,u_points=6]
                                        [--b-max 3] [--start A,B] [--max-evals 40]
                                        [--evaluate A,B] [--write docs/validation.md]
--evaluate skips the fit and reports the curve A DOD^-B (the constants compiled into the binary).
Python 3 standard library only. Each evaluation is four lifetimes on the coarse grid."""
import argparse, json, math, os, subprocess, sys, tempfile, time

PAPER2 = [("ddp", 2297.0), ("sr", 1874.0), ("cdcs", 1602.0), ("unmanaged", 1365.0)]
PAPER3 = [("ddp", 2000.0), ("sr", 1824.0), ("cdcs", 1667.0)]
# the points of core/wear_curves.c's table, computed the same way (bit for bit)
NODES = [0.2 + 0.05 * i for i in range(16)] + [1.0]


def curve(a, b):
    return {"x": NODES, "y": [a * d ** -b for d in NODES]}


def lives(args, a, b, where, settings, strategies):
    """The lives (days to end of life) of the strategies with the curve (a, b)."""
    veh = {"base": "sedan-lfp", "battery": {"cycle_life": curve(a, b)}}
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(veh, f)
        path = f.name
    try:
        cmd = [args.bin, "compare", "--vehicle", path, *where, "--strategies", ",".join(strategies),
               "--strategy-params", settings, "--dp", args.dp, "--threads", str(args.threads), "--json"]
        out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    finally:
        os.unlink(path)
    rows = json.loads(out)["strategies"]
    return [r["days"] for r in rows]


def paper2_lives(args, a, b):
    return lives(args, a, b, ["--cycle", "commute"], "setting=sr-paper2,fallback_cs=1", [s for s, _ in PAPER2])


def paper3_lives(args, a, b):
    return lives(args, a, b, ["--bank", "hwfet-161"], "setting=sr-paper3", [s for s, _ in PAPER3])


def residuals(got, want):
    return [math.log(g / w) for g, (_, w) in zip(got, want)]


def nelder_mead(f, x0, step, max_evals, tol=1e-3):
    """Minimises f over R^2 from x0 (simplex of the given steps)."""
    pts = [list(x0), [x0[0] + step[0], x0[1]], [x0[0], x0[1] + step[1]]]
    vals = [f(p) for p in pts]
    evals = 3
    while evals < max_evals:
        order = sorted(range(3), key=lambda i: vals[i])
        pts, vals = [pts[i] for i in order], [vals[i] for i in order]
        if vals[2] - vals[0] < tol:
            break
        c = [(pts[0][k] + pts[1][k]) / 2 for k in range(2)]
        xr = [c[k] + (c[k] - pts[2][k]) for k in range(2)]
        fr = f(xr); evals += 1
        if fr < vals[0]:
            xe = [c[k] + 2 * (c[k] - pts[2][k]) for k in range(2)]
            fe = f(xe); evals += 1
            pts[2], vals[2] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < vals[1]:
            pts[2], vals[2] = xr, fr
        else:
            xc = [c[k] + 0.5 * (pts[2][k] - c[k]) for k in range(2)]
            fc = f(xc); evals += 1
            if fc < vals[2]:
                pts[2], vals[2] = xc, fc
            else:
                for i in (1, 2):
                    pts[i] = [pts[0][k] + 0.5 * (pts[i][k] - pts[0][k]) for k in range(2)]
                    vals[i] = f(pts[i]); evals += 1
    best = min(range(3), key=lambda i: vals[i])
    return pts[best], vals[best], evals


def block(args, a, b, fit2, pred3, cost, evals, wall):
    bound = f" (at the bound b <= {args.b_max:g})" if abs(b - args.b_max) < 1e-9 else ""
    k = [d * a * d ** -b for d in NODES]
    how = f"{evals} evaluations of four lifetimes" if evals else "the constants evaluated"
    lines = [
        f"Fitted by `python3 tools/fit_cycle_life.py` ({how}, DP grid "
        f"`{args.dp}`, {wall:.0f} s wall): **n(DOD) = {a:.0f} DOD^-{b:.3f}**{bound} cycles to end of life, "
        f"i.e. a lifetime throughput K = DOD n of {max(k):.0f} full cycles at 20 % DOD falling to "
        f"{k[-1]:.0f} at 100 % (the default Naumann curve: 22 398 to 8 563). Sum of squared log "
        f"residuals {cost:.4f}. The named alternative `fit-thesis-paper2` carries these constants.",
        "",
        "| paper | strategy | thesis life (d) | with the fitted curve (d) | log residual |",
        "| --- | --- | --- | --- | --- |",
    ]
    for (s, t), g in zip(PAPER2, fit2):
        lines.append(f"| 2 (fitted) | {s} | {t:.0f} | {g} | {math.log(g / t):+.3f} |")
    for (s, t), g in zip(PAPER3, pred3):
        lines.append(f"| 3 (predicted) | {s} | {t:.0f} | {g} | {math.log(g / t):+.3f} |")
    r3 = residuals(pred3, PAPER3)
    lines += ["", f"Out of sample (paper 3) the RMS log residual is {math.sqrt(sum(x * x for x in r3) / len(r3)):.3f} "
              f"against {math.sqrt(cost / len(PAPER2)):.3f} in sample (paper 2)."]
    return "\n".join(lines) + "\n"


def write_block(path, name, body):
    doc = open(path).read()
    a, b = f"<!-- reproduce:{name} -->", f"<!-- /reproduce:{name} -->"
    i, j = doc.find(a), doc.find(b)
    if i < 0 or j < 0:
        sys.exit(f"fit_cycle_life: {path} has no {a} ... {b} block")
    open(path, "w").write(doc[: i + len(a)] + "\n" + body + doc[j:])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--bin", default="build/phevlife")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--dp", default="decision_s=400,soc_points=51,u_points=6")
    p.add_argument("--max-evals", type=int, default=40)
    p.add_argument("--b-max", type=float, default=3.0)
    p.add_argument("--start", default="7900,1.0", help="the first simplex point a,b")
    p.add_argument("--evaluate", help="a,b: report this curve instead of fitting")
    p.add_argument("--write")
    args = p.parse_args()
    t0 = time.time()
    cache = {}

    def cost(x):
        # beyond the bound the curve is the bound's, plus a penalty that turns the simplex back
        a, b = math.exp(x[0]), min(x[1], args.b_max)
        key = (round(x[0], 6), round(b, 6))
        if key not in cache:
            got = paper2_lives(args, a, b)
            cache[key] = sum(r * r for r in residuals(got, PAPER2))
            print(f"a {a:9.1f}  b {b:6.3f}  lives {got}  cost {cache[key]:.4f}", file=sys.stderr, flush=True)
        return cache[key] + 10.0 * max(0.0, x[1] - args.b_max) ** 2

    if args.evaluate:
        a, b = (float(v) for v in args.evaluate.split(","))
        evals = 0
    else:
        a0, b0 = (float(v) for v in args.start.split(","))
        x, c, evals = nelder_mead(cost, [math.log(a0), b0], [0.3, 0.2], args.max_evals)
        # the constants as printed below, so that the binary's curve is this very curve
        a, b = round(math.exp(x[0]), 1), round(min(x[1], args.b_max), 4)
    fit2 = paper2_lives(args, a, b)
    c = sum(r * r for r in residuals(fit2, PAPER2))
    pred3 = paper3_lives(args, a, b)
    text = block(args, a, b, fit2, pred3, c, evals, time.time() - t0)
    print(text)
    print(f"#define FIT_PAPER2_A {a:.1f}\n#define FIT_PAPER2_B {b:.4f}")
    if args.write:
        write_block(args.write, "fit", text)


if __name__ == "__main__":
    main()
