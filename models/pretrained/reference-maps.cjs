// What make-reference.cjs and make-reference-v3.cjs share: the test inputs and how a feature map
// is kept in a reference file.
"use strict";

// Pixel (n, y, x, c) of the test inputs, in [0, 1]; the same formula as the C++ test.
function Input(n, y, x, c) {
  return 0.5 + 0.45 * Math.sin(0.071 * y * (c + 1) + 0.113 * x + 1.7 * n) *
                   Math.cos(0.029 * x * (2 - c) - 0.05 * y + 0.3 * n);
}

// N x 224 x 224 x 3 inputs (NHWC), times `scale`.
function InputData(N, scale) {
  const H = 224, W = 224;
  const data = new Float32Array(N * H * W * 3);
  let i = 0;
  for (let n = 0; n < N; ++n)
    for (let y = 0; y < H; ++y)
      for (let x = 0; x < W; ++x)
        for (let c = 0; c < 3; ++c) data[i++] = scale * Input(n, y, x, c);
  return { data, shape: [N, H, W, 3] };
}

// Each tensor's shape (NHWC), mean and values at 256 fixed flat indices (NHWC order).
async function KeepMaps(tensors, labels) {
  const maps = [];
  for (let k = 0; k < tensors.length; ++k) {
    const t = tensors[k];
    const v = await t.data();
    const count = Math.min(256, v.length);
    const indices = [], values = [];
    for (let j = 0; j < count; ++j) {
      const idx = Math.floor((j * 2654435761) % v.length);
      indices.push(idx);
      values.push(v[idx]);
    }
    let sum = 0;
    for (const a of v) sum += a;
    maps.push({ layer: labels[k], shape: t.shape, mean: sum / v.length, indices, values });
  }
  return maps;
}

module.exports = { InputData, KeepMaps };
