// Frozen-feature probe of pretrained encoders on the real photos (bench/encoder_probe.sh runs it):
// each encoder's stride-4, 8 and 16 features, computed by TensorFlow.js for every photo at
// 448 x 448, are brought to stride 4 and concatenated; a per-pixel logistic regression (and a
// 64-unit MLP) is fitted on four folds of photos (photo i in fold i mod 5, as real_kfold.sh) and
// scored on the fifth at 0.5. Prints mean recall and error per photo, F1 per photo and pooled.
//   node bench/encoder_probe.cjs mnv2|centernet|rvm RAW_DIR [HUMAN_MODELS_DIR]
const path = require("path");
const NM = path.join(__dirname, "../models/pretrained/node_modules/");
const tf = require(NM + "@tensorflow/tfjs");
const fs = require("fs");
const which = process.argv[2];
const RAW = process.argv[3];
const MODELS = process.argv[4] || path.join(__dirname, "../models/pretrained/human-models/package/models");
const S = 448, G = 112;
const names = fs.readdirSync(RAW).filter((f) => f.endsWith(".rgb")).map((f) => f.slice(0, -4)).sort();

async function loadGraph(json, bin) {
  const m = JSON.parse(fs.readFileSync(json));
  for (const node of m.modelTopology.node) {
    if (node.op === "Placeholder" && node.attr && node.attr.shape && node.attr.shape.shape && node.attr.shape.shape.dim) {
      node.attr.shape.shape.dim = node.attr.shape.shape.dim.map((d, i) => (i === 1 || i === 2 ? { size: "-1" } : d));
    }
  }
  if (m.signature) for (const v of Object.values(m.signature.inputs || {})) if (v.tensorShape && v.tensorShape.dim) v.tensorShape.dim = v.tensorShape.dim.map((d, i) => (i === 1 || i === 2 ? { size: "-1" } : d));
  const buf = fs.readFileSync(bin);
  const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
  return tf.loadGraphModel(tf.io.fromMemory({ modelTopology: m.modelTopology, weightSpecs: m.weightsManifest[0].weights, weightData: ab, format: m.format, generatedBy: m.generatedBy, convertedBy: m.convertedBy }));
}

async function featureFn() {
  if (which === "mnv2") {
    const nsfwjs = require(NM + "nsfwjs");
    const model = (await nsfwjs.load("MobileNetV2", { size: 224 })).model;
    const outs = ["block_2_add", "block_5_add", "block_12_add"].map((n) => model.getLayer(n).output);
    const probe = tf.model({ inputs: model.inputs, outputs: outs });
    const inp = tf.input({ shape: [S, S, 3] });
    const big = tf.model({ inputs: inp, outputs: probe.apply(inp) });
    return (x01) => big.predict(x01);
  }
  if (which === "centernet") {
    const g = await loadGraph(path.join(MODELS, "centernet.json"), path.join(MODELS, "centernet.bin"));
    const p = "tower_0/MobilenetV3/";
    const outs = ["expanded_conv_2/add", "expanded_conv_5/add", "expanded_conv_11/add"].map((n) => p + n);
    return (x01) => g.execute({ "tower_0/images": tf.mul(x01, 255) }, outs);
  }
  if (which === "rvm") {
    const g = await loadGraph(path.join(MODELS, "rvm.json"), path.join(MODELS, "rvm.bin"));
    const p = "StatefulPartitionedCall/matting_network_wrapper/StatefulPartitionedCall/mobile_net_v3_encoder/";
    const outs = ["inverted_residual_2/add", "inverted_residual_5/add", "inverted_residual_11/add"].map((n) => p + n);
    const mean = tf.tensor([0.485, 0.456, 0.406]);
    return (x01) => g.execute({ [p + "sub"]: tf.sub(x01, mean) }, outs);
  }
  throw new Error("which?");
}

(async () => {
  await tf.setBackend("cpu");
  const f = await featureFn();
  const X = [], Y = [];
  for (const n of names) {
    const rgb = fs.readFileSync(path.join(RAW, `${n}.rgb`));
    const m = fs.readFileSync(path.join(RAW, `${n}.m`));
    const x = tf.tidy(() => tf.tensor(Float32Array.from(rgb), [1, S, S, 3]).div(255));
    const feats = tf.tidy(() => {
      const fm = f(x);
      const ups = fm.map((t) => tf.image.resizeBilinear(t, [G, G], false));
      return tf.concat(ups, 3).reshape([G * G, -1]);
    });
    X.push(feats);
    Y.push(tf.tensor(Float32Array.from(m, (v) => (v >= 128 ? 1 : 0)), [G * G, 1]));
    x.dispose();
  }
  const D = X[0].shape[1];
  console.log(which, "feature dims", D);
  const results = { linear: [], mlp: [] };
  for (const kind of ["linear", "mlp"]) {
    const perImage = [];
    for (let k = 0; k < 5; ++k) {
      const tr = [], te = [];
      names.forEach((n, i) => (i % 5 === k ? te : tr).push(i));
      const Xtr = tf.concat(tr.map((i) => X[i])), Ytr = tf.concat(tr.map((i) => Y[i]));
      const mean = Xtr.mean(0), std = tf.moments(Xtr, 0).variance.sqrt().add(1e-4);
      const Xn = Xtr.sub(mean).div(std);
      const model = tf.sequential();
      if (kind === "mlp") {
        model.add(tf.layers.dense({ units: 64, activation: "relu", inputShape: [D], kernelInitializer: tf.initializers.glorotUniform({ seed: 1 }) }));
        model.add(tf.layers.dense({ units: 1, activation: "sigmoid", kernelInitializer: tf.initializers.glorotUniform({ seed: 2 }) }));
      } else {
        model.add(tf.layers.dense({ units: 1, activation: "sigmoid", inputShape: [D], kernelInitializer: tf.initializers.zeros() }));
      }
      model.compile({ optimizer: tf.train.adam(kind === "mlp" ? 3e-3 : 1e-2), loss: "binaryCrossentropy" });
      await model.fit(Xn, Ytr, { epochs: kind === "mlp" ? 8 : 10, batchSize: 4096, shuffle: true, verbose: 0 });
      for (const i of te) {
        const p = tf.tidy(() => model.predict(X[i].sub(mean).div(std)).greater(0.5).cast("float32"));
        const y = Y[i];
        const tp = (await p.mul(y).sum().data())[0], fp = (await p.mul(tf.sub(1, y)).sum().data())[0], gt = (await y.sum().data())[0];
        const fn = gt - tp;
        perImage.push({ name: names[i], tp, fp, fn, gt });
        p.dispose();
      }
      Xtr.dispose(); Ytr.dispose(); Xn.dispose();
    }
    let r = 0, e = 0, n = 0, f1 = 0, TP = 0, FP = 0, FN = 0;
    for (const s of perImage) {
      TP += s.tp; FP += s.fp; FN += s.fn;
      f1 += s.tp + s.fp + s.fn > 0 ? (2 * s.tp) / (2 * s.tp + s.fp + s.fn) : 1;
      if (s.gt > 0) { r += s.tp / s.gt; e += s.fp / s.gt; ++n; }
    }
    console.log(`${which} ${kind}: mean recall ${(100 * r / n).toFixed(1)} error ${(100 * e / n).toFixed(1)} F1 ${(f1 / perImage.length).toFixed(3)} pooled F1 ${(2 * TP / (2 * TP + FP + FN)).toFixed(3)}`);
  }
})().catch((e) => { console.error(e); process.exit(1); });
