// Reference outputs of the MobileNetV2 that nsfwjs ships, computed by TensorFlow.js itself (CPU
// backend, pure JavaScript), for the import's exactness test (src/segment/pretrained_test.cc).
//   cd models/pretrained && npm ci && node make-reference.cjs ../../src/segment/testdata/mobilenetv2_reference.json
// The inputs are a formula both sides compute (Input below); for each feature map the encoder
// uses and for the classifier's output, the file keeps its shape (NHWC), its mean and its values
// at 256 fixed flat indices (NHWC order).
const tf = require("@tensorflow/tfjs");
const nsfwjs = require("nsfwjs");

// Pixel (n, y, x, c) of the test inputs, in [0, 1]; the same formula as the C++ test.
function Input(n, y, x, c) {
  return 0.5 + 0.45 * Math.sin(0.071 * y * (c + 1) + 0.113 * x + 1.7 * n) *
                   Math.cos(0.029 * x * (2 - c) - 0.05 * y + 0.3 * n);
}

(async () => {
  await tf.setBackend("cpu");
  const model = (await nsfwjs.load("MobileNetV2", { size: 224 })).model;
  const names = ["expanded_conv_project_BN", "block_2_add", "block_5_add", "block_12_add",
                 "out_relu"];
  const outputs = names.map((n) => model.getLayer(n).output);
  outputs.push(model.outputs[0]);
  const probe = tf.model({ inputs: model.inputs, outputs });
  const N = 2, H = 224, W = 224;
  const data = new Float32Array(N * H * W * 3);
  let i = 0;
  for (let n = 0; n < N; ++n)
    for (let y = 0; y < H; ++y)
      for (let x = 0; x < W; ++x)
        for (let c = 0; c < 3; ++c) data[i++] = Input(n, y, x, c);
  const results = probe.predict(tf.tensor4d(data, [N, H, W, 3]));
  const maps = [];
  const labels = names.concat(["classifier_softmax"]);
  for (let k = 0; k < results.length; ++k) {
    const t = results[k];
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
  require("fs").writeFileSync(process.argv[2], JSON.stringify({
    source: "nsfwjs@4.4.0 dist/models/mobilenet_v2, @tensorflow/tfjs@4.22.0 cpu backend",
    input: "0.5 + 0.45 sin(0.071 y (c + 1) + 0.113 x + 1.7 n) cos(0.029 x (2 - c) - 0.05 y + 0.3 n), N=2, 224x224x3, NHWC",
    maps }, null, 1) + "\n");
})();
