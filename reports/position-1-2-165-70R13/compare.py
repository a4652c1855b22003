"""Level differences between the FE transfer mobility and the transfer predicted by
the driving-point fits (the *_driving_point_at_receiver.csv curves), per model band.
Run from the repository root: python3 reports/position-1-2-165-70R13/compare.py"""
import json
import math

D = "reports/position-1-2-165-70R13"
FE = "measurements/fe_165-70R13_smooth.receiver.csv"
BANDS = {"ring": (20, 400), "timoshenko": (20, 400), "plate": (50, 2000)}


def curve(path):
    out = {}
    for line in open(path):
        if line[:1].isdigit():
            f, re_, im = (float(x) for x in line.split(","))
            out[f] = complex(re_, im)
    return out


fe = curve(FE)
print("model       band Hz     fit at 1: rms dB   fit at 2: rms dB   1 predicting 2: rms / max dB")
for m, (lo, hi) in BANDS.items():
    pred = curve(f"{D}/{m}_driving_point_at_receiver.csv")
    d = [20 * math.log10(abs(pred[f]) / abs(fe[f])) for f in sorted(pred) if lo <= f <= hi and f in fe]
    rms = math.sqrt(sum(x * x for x in d) / len(d))
    fits = []
    for pos in ("driving_point", "transfer"):
        r = json.load(open(f"{D}/{m}_{pos}.json"))
        fits.append(r["residuals"]["rms_db"])
    print(f"{m:<11} {lo:>4}–{hi:<5}  {fits[0]:>14.2f}   {fits[1]:>16.2f}   {rms:>13.2f} / {max(abs(x) for x in d):.1f} ({len(d)} lines)")
