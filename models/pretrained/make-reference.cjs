// Reference outputs of the MobileNetV2 that nsfwjs ships, computed by TensorFlow.js itself (CPU
// backend, pure JavaScript), for the import's exactness test (src/segment/pretrained_test.cc).
//   cd models/pretrained && npm ci && node make-reference.cjs ../../src/segment/testdata/mobilenetv2_reference.json
// The inputs are a formula both sides compute (reference-maps.cjs); for each feature map the encoder
// uses and for the classifier's output, the file keeps its shape (NHWC), its mean and its values
// at 256 fixed flat indices (NHWC order).
const tf = require("@tensorflow/tfjs");
const nsfwjs = require("nsfwjs");

const { InputData, KeepMaps } = require("./reference-maps.cjs");

(async () => {
  await tf.setBackend("cpu");
  const model = (await nsfwjs.load("MobileNetV2", { size: 224 })).model;
  const names = ["expanded_conv_project_BN", "block_2_add", "block_5_add", "block_12_add",
                 "out_relu"];
  const outputs = names.map((n) => model.getLayer(n).output);
  outputs.push(model.outputs[0]);
  const probe = tf.model({ inputs: model.inputs, outputs });
  const input = InputData(2, 1);
  const results = probe.predict(tf.tensor4d(input.data, input.shape));
  const maps = await KeepMaps(results, names.concat(["classifier_softmax"]));
  require("fs").writeFileSync(process.argv[2], JSON.stringify({
    source: "nsfwjs@4.4.0 dist/models/mobilenet_v2, @tensorflow/tfjs@4.22.0 cpu backend",
    input: "0.5 + 0.45 sin(0.071 y (c + 1) + 0.113 x + 1.7 n) cos(0.029 x (2 - c) - 0.05 y + 0.3 n), N=2, 224x224x3, NHWC",
    maps }, null, 1) + "\n");
})();
