"""The paper's Fig. 7 extended: tyrefit's FE mobility of the smooth, grooved and
patterned 165/70R13 (measurements/fe_165-70R13_{smooth,grooved,patterned}.csv and
their .receiver.csv), driving point (position 1) and receiver at 30 degrees
(position 2), as level 20 log10(|Y| / 1 m/(N s)) on a log frequency axis.

Writes reports/fe-165-70R13-patterned/fig7_extended.svg and prints the level
differences between the curves per band. Standard library only.
Run from the repository root: python3 reports/fe-165-70R13-patterned/fig7.py"""
import html
import math

D = "reports/fe-165-70R13-patterned"
CASES = [
    ("smooth", "#1f4e9c", ""),
    ("grooved", "#c03a2b", "6,3"),
    ("patterned", "#2a8f3c", "2,2"),
]
PANELS = [
    ("", "driving point", "driving point (position 1)"),
    (".receiver", "receiver", "receiver at 30° (position 2)"),
]
BANDS = [(20, 400), (400, 1000), (1000, 2000), (20, 2000)]


def curve(path):
    out = []
    for line in open(path):
        if line[:1].isdigit():
            f, re_, im = (float(x) for x in line.split(","))
            out.append((f, 20 * math.log10(abs(complex(re_, im)))))
    return out


def panel(x0, y0, w, h, title, curves):
    fmin, fmax = 20.0, 2000.0
    lmin = 10 * math.floor(min(l for c in curves.values() for _, l in c) / 10)
    lmax = 10 * math.ceil(max(l for c in curves.values() for _, l in c) / 10)
    tx = lambda f: x0 + w * math.log10(f / fmin) / math.log10(fmax / fmin)
    ty = lambda l: y0 + h * (lmax - l) / (lmax - lmin)
    s = [f'<rect x="{x0}" y="{y0}" width="{w}" height="{h}" fill="none" stroke="#000"/>']
    s.append(f'<text x="{x0 + w / 2}" y="{y0 - 8}" text-anchor="middle" font-size="13">{html.escape(title)}</text>')
    for f in [20, 50, 100, 200, 500, 1000, 2000]:
        x = tx(f)
        s.append(f'<line x1="{x:.1f}" y1="{y0}" x2="{x:.1f}" y2="{y0 + h}" stroke="#ddd"/>')
        s.append(f'<text x="{x:.1f}" y="{y0 + h + 15}" text-anchor="middle" font-size="11">{f}</text>')
    for l in range(int(lmin), int(lmax) + 1, 10):
        y = ty(l)
        s.append(f'<line x1="{x0}" y1="{y:.1f}" x2="{x0 + w}" y2="{y:.1f}" stroke="#ddd"/>')
        s.append(f'<text x="{x0 - 5}" y="{y + 4:.1f}" text-anchor="end" font-size="11">{l}</text>')
    s.append(f'<text x="{x0 + w / 2}" y="{y0 + h + 32}" text-anchor="middle" font-size="12">frequency (Hz)</text>')
    s.append(
        f'<text x="{x0 - 38}" y="{y0 + h / 2}" text-anchor="middle" font-size="12" '
        f'transform="rotate(-90 {x0 - 38} {y0 + h / 2})">level (dB re 1 m/(N s))</text>'
    )
    for name, colour, dash in CASES:
        pts = " ".join(f"{tx(f):.2f},{ty(l):.2f}" for f, l in curves[name])
        d = f' stroke-dasharray="{dash}"' if dash else ""
        s.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" stroke-width="1.4"{d}/>')
    for i, (name, colour, dash) in enumerate(CASES):
        y = y0 + 16 + 16 * i
        d = f' stroke-dasharray="{dash}"' if dash else ""
        s.append(f'<line x1="{x0 + w - 150}" y1="{y}" x2="{x0 + w - 120}" y2="{y}" stroke="{colour}" stroke-width="1.4"{d}/>')
        s.append(f'<text x="{x0 + w - 114}" y="{y + 4}" font-size="11">{name}</text>')
    return s


def main():
    width, height = 760, 660
    svg = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif">',
        f'<rect width="{width}" height="{height}" fill="#fff"/>',
    ]
    print("level difference (dB): rms / mean over the band")
    for k, (suffix, label, title) in enumerate(PANELS):
        curves = {n: curve(f"measurements/fe_165-70R13_{n}{suffix}.csv") for n, _, _ in CASES}
        svg += panel(80, 40 + 320 * k, 640, 240, "165/70R13, tyrefit periodic FE, no pre-stress: " + title, curves)
        for a, b in [("grooved", "smooth"), ("patterned", "grooved"), ("patterned", "smooth")]:
            ya, yb = dict(curves[a]), dict(curves[b])
            cells = []
            for lo, hi in BANDS:
                d = [ya[f] - yb[f] for f in sorted(ya) if lo <= f <= hi and f in yb]
                rms = math.sqrt(sum(x * x for x in d) / len(d))
                cells.append(f"{lo}-{hi} Hz {rms:5.2f} / {sum(d) / len(d):+5.2f}")
            print(f"{label:<13} {a} - {b}: " + ";  ".join(cells))
    svg.append("</svg>")
    with open(f"{D}/fig7_extended.svg", "w") as f:
        f.write("\n".join(svg) + "\n")


main()
