// The pooling of real-photo scores shared by bench/real_kfold.sh and bench/real_thresholds.sh:
// `jointdq evaluate-2d --json` images in, one table row out.
"use strict";

// Mean recall and error per photo over the photos with true damage, F1 averaged over all the
// photos, and recall and error pooled over their pixels.
function summarise(images) {
  let r = 0, e = 0, f1 = 0, n = 0, tp = 0, fp = 0, fn = 0;
  for (const im of images) {
    tp += im.tp_px; fp += im.fp_px; fn += im.fn_px; f1 += im.f1;
    if (im.recall !== null) { r += im.recall; e += im.error; ++n; }
  }
  return { images: images.length, scored: n, recall: r / n, error: e / n, f1: f1 / images.length,
           pooled_recall: tp / (tp + fn), pooled_error: fp / (tp + fn) };
}

const pct = (v) => (100 * v).toFixed(1).padStart(6) + " %";

const header = (label) => `${label.padEnd(22)} scored   recall    error      F1  pooled R  pooled E`;

const row = (label, s) =>
  `${label.padEnd(22)} ${String(s.scored).padStart(3)}/${String(s.images).padEnd(3)}` +
  `${pct(s.recall)} ${pct(s.error)} ${s.f1.toFixed(3).padStart(7)} ${pct(s.pooled_recall)} ` +
  `${pct(s.pooled_error)}`;

module.exports = { summarise, header, row };
