"""Reference feature values for tests/testsuite/golden/features.rs (numpy, scipy, colour-science).

Usage: ref_features.py IN.json OUT.json
IN: {"moments": [[...], ...], "fft": {"channels": [[...]], "fs": F, "n_fft": N, "f_lo": A, "f_hi": B},
     "rgb": [[r, g, b], ...]}
OUT: {"moments": [[mean, std, skew, kurt], ...], "fft": [[...], ...], "cam16ucs": [[J', a', b'], ...]}
"""
import json
import sys
import warnings

import numpy as np
from scipy import stats


def main():
    src, dst = sys.argv[1], sys.argv[2]
    with open(src) as f:
        inp = json.load(f)
    out = {}
    mom = []
    for ch in inp["moments"]:
        x = np.asarray(ch, dtype=np.float64)
        # Population std (ddof=0), biased skewness, Pearson kurtosis (fisher=False).
        mom.append([float(x.mean()), float(x.std()), float(stats.skew(x)), float(stats.kurtosis(x, fisher=False))])
    out["moments"] = mom
    fft = inp["fft"]
    n = fft["n_fft"]
    k = np.arange(n // 2 + 1)
    freqs = k * fft["fs"] / n
    keep = (freqs >= fft["f_lo"] - 1e-9) & (freqs <= fft["f_hi"] + 1e-9)
    out["fft"] = [np.abs(np.fft.rfft(np.asarray(ch, dtype=np.float64), n))[keep].tolist() for ch in fft["channels"]]
    out["fft_first_bin"] = int(k[keep][0])
    if "spectrogram" in inp:
        sp = inp["spectrogram"]
        wl, wo, hamming = sp["window_s"], sp["overlap_s"], sp["hamming"]
        chans = [(np.asarray(c["data"], dtype=np.float64), c["fs"]) for c in sp["channels"]]
        ref = max(range(len(chans)), key=lambda i: chans[i][1])
        n_ref, fs_ref = len(chans[ref][0]), chans[ref][1]
        l_ref = int(np.ceil(wl * fs_ref - 1e-9))
        hop_ref = int(np.floor((wl - wo) * fs_ref + 1e-9))
        n_wind = (n_ref - l_ref) // hop_ref + 1
        n_freq = l_ref // 2 + 1
        s_out = np.zeros((n_wind, n_freq, len(chans)))
        for c, (x, fs) in enumerate(chans):
            l = int(np.ceil(wl * fs - 1e-9))
            win = np.hamming(l) if hamming else np.ones(l)
            for w in range(n_wind):
                a = int(np.floor(w * (wl - wo) * fs + 1e-9))
                m = np.abs(np.fft.rfft(x[a:a + l] * win)) / l  # eq. 1: 1/N normalisation
                m[1:(l + 1) // 2] *= 2  # eq. 5: double all but DC (and Nyquist for even l)
                src = (np.arange(n_freq) * len(m)) // n_freq
                s_out[w, :, c] = m[src]
        out["spectrogram"] = {"shape": list(s_out.shape), "data": s_out.ravel().tolist()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour

        rgb = np.asarray(inp["rgb"], dtype=np.float64)
        # colour.convert works on the [0, 1] scale: J'a'b' / 100.
        out["cam16ucs"] = (colour.convert(rgb, "sRGB", "CAM16UCS") * 100).tolist()
    with open(dst, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
