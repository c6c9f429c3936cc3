// How much of the true damage a camera can see: for the held-out frames of segment_eval (the same
// seeds, surfaces and camera effects), renders every scene twice, with its spalls and with them
// removed, and calls a true damage pixel visible when the spalls change its clean picture (the
// phone's exposure, tone curve and blur, without noise or JPEG) by at least tau grey levels in
// some channel. The sensor noise is about 2.5 levels at mid grey. Prints, per surface and
// overall, the share of the true damage that is visible at several tau, and scores a model on
// the visible and the invisible damage apart: its recall on each, and the paper's mean recall
// and error per image when the invisible damage is left out of the truth. Last, the model's mean
// recall per scored frame by the size of the ground pixel at the picture's centre.
//
// A pixel whose own picture does not change can still be inferred from its neighbours (the floor
// of a spall inside a visible rim), so the visible share is not a strict bound on recall; the
// split of the misses between the two kinds says which limits the model.
//
// Usage: visibility_eval [--model PATH] [--frames N] [--seed S] [--threads T] [--tau LEVELS]
//                        [--out DIR]
// --out writes a picture per frame: visible damage found green, missed orange; invisible damage
// found blue, missed red; false damage magenta.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "core/allocator.h"
#include "segment/model_file.h"
#include "segment/predictor.h"
#include "synth/camera_effects.h"
#include "synth/renderer.h"
#include "synth/synth.h"

namespace fs = std::filesystem;
using namespace jointdq;

namespace {

constexpr double kMinDamageFraction = 0.0005;  // segment_eval's "scored" frames
constexpr int kTaus[] = {1, 2, 4, 8, 16};

struct Tally {
  double truth = 0, visible[std::size(kTaus)] = {};
  double tp_vis = 0, fn_vis = 0, tp_invis = 0, fn_invis = 0, fp = 0;
  // per-image means over scored frames
  double visible_share = 0, recall = 0, recall_vis = 0, error_vis = 0;
  int scored = 0;

  void Print(const char* name) const {
    std::printf("%-8s %6d", name, scored);
    for (size_t t = 0; t < std::size(kTaus); ++t)
      std::printf(" %6.1f", truth > 0 ? 100 * visible[t] / truth : NAN);
    const double vis = tp_vis + fn_vis, invis = tp_invis + fn_invis;
    std::printf(" %8.1f %8.1f %8.1f %8.1f %8.1f %8.1f %8.1f\n",
                scored ? 100 * visible_share / scored : NAN, vis > 0 ? 100 * tp_vis / vis : NAN,
                invis > 0 ? 100 * tp_invis / invis : NAN,
                fn_vis + fn_invis > 0 ? 100 * fn_invis / (fn_vis + fn_invis) : NAN,
                scored ? 100 * recall / scored : NAN, scored ? 100 * recall_vis / scored : NAN,
                scored ? 100 * error_vis / scored : NAN);
  }
  void Add(const Tally& o) {
    truth += o.truth;
    for (size_t t = 0; t < std::size(kTaus); ++t) visible[t] += o.visible[t];
    tp_vis += o.tp_vis, fn_vis += o.fn_vis, tp_invis += o.tp_invis, fn_invis += o.fn_invis;
    fp += o.fp;
    visible_share += o.visible_share, recall += o.recall, recall_vis += o.recall_vis;
    error_vis += o.error_vis, scored += o.scored;
  }
};

}  // namespace

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  fs::path model = segment::DefaultModelPath();
  int frames = 6;
  std::uint64_t seed = 900000;
  int threads = 2;
  int tau = 4;
  fs::path out;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::printf(
          "usage: visibility_eval [--model PATH] [--frames N] [--seed S] [--threads T] "
          "[--tau LEVELS] [--out DIR]\n");
      return 0;
    }
  }
  if (argc % 2 == 0) {
    std::fprintf(stderr, "visibility_eval: every option takes a value (see --help)\n");
    return 2;
  }
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--model") {
      model = argv[i + 1];
    } else if (k == "--frames") {
      frames = std::atoi(argv[i + 1]);
    } else if (k == "--seed") {
      seed = std::strtoull(argv[i + 1], nullptr, 10);
    } else if (k == "--threads") {
      threads = std::atoi(argv[i + 1]);
    } else if (k == "--tau") {
      tau = std::atoi(argv[i + 1]);
    } else if (k == "--out") {
      out = argv[i + 1];
    } else {
      std::fprintf(stderr, "visibility_eval: unknown option %s (see --help)\n", k.c_str());
      return 2;
    }
  }
  if (frames < 1 || threads < 1 || tau < 1) {
    std::fprintf(stderr, "visibility_eval: --frames, --threads and --tau must be at least 1\n");
    return 2;
  }
  try {
    if (!out.empty()) fs::create_directories(out);
    segment::SetThreads(threads);
    segment::DamagePredictor predictor = segment::DamagePredictor::FromFile(model, "cpu");
    const double threshold = predictor.info().probability_threshold;
    std::printf(
        "model %s (threshold %.2f), %d held-out frames per surface at 1920x1080, seeds from "
        "%llu; the model's split at tau = %d grey levels\n\n",
        model.string().c_str(), threshold, frames, static_cast<unsigned long long>(seed), tau);
    std::printf("%-8s %6s", "surface", "scored");
    for (int t : kTaus) std::printf(" %5s%d", "vis>=", t);
    std::printf(" %8s %8s %8s %8s %8s %8s %8s\n", "mean vis", "R vis", "R invis", "FN invis",
                "mean R", "mean Rv", "mean Ev");
    Tally all;
    std::vector<std::tuple<double, double, double>> by_ground_px;  // mm, recall, visible share
    int k = 0;
    for (const char* surface : {"sidewalk", "parking", "jpcp", "random"}) {
      synth::SynthOptions o;
      o.seed = seed + 1000 * k++;
      o.surface = synth::ParseSurfaceChoice(surface);
      o.dataset = frames;
      o.threads = threads;
      Tally tally;
      const std::vector<synth::DatasetSample> samples = synth::DrawDataset(o);
      for (size_t n = 0; n < samples.size(); ++n) {
        const synth::DatasetSample& s = samples[n];
        const synth::Scene scene = synth::BuildScene(s.scene);
        const synth::RenderedFrame damaged = synth::Render(scene, s.intrinsics, s.cam_from_world);
        synth::SceneSpec sound_spec = s.scene;
        sound_spec.spalls.clear();
        const synth::Scene sound_scene = synth::BuildScene(sound_spec);
        const synth::RenderedFrame sound =
            synth::Render(sound_scene, s.intrinsics, s.cam_from_world);

        // The picture the model sees (as `jointdq synth --dataset` writes it), and both clean
        // pictures under the same exposure.
        const std::vector<std::uint8_t> rgb = synth::ApplyCameraEffects(damaged, s.effects);
        synth::CameraEffects clean = s.effects;
        clean.noise = 0;
        clean.jpeg_quality = 0;
        const std::vector<std::uint8_t> a = synth::ApplyCameraEffects(damaged, clean);
        clean.exposure_bias *= synth::AutoExposureKey(sound) / synth::AutoExposureKey(damaged);
        const std::vector<std::uint8_t> b = synth::ApplyCameraEffects(sound, clean);

        const int w = damaged.width, h = damaged.height;
        cv::Mat bgr;
        cv::cvtColor(cv::Mat(h, w, CV_8UC3, const_cast<std::uint8_t*>(rgb.data())), bgr,
                     cv::COLOR_RGB2BGR);
        const cv::Mat pred = predictor.Predict(bgr) >= threshold;

        Tally f;
        double tp = 0, tp_restricted = 0, fp = 0;
        cv::Mat picture;
        if (!out.empty()) picture = bgr * 0.5;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) {
            const size_t px = static_cast<size_t>(y) * w + x;
            const bool p = pred.data[px] != 0, t = damaged.mask[px] != 0;
            cv::Vec3b colour(0, 0, 0);
            bool paint = false;
            if (!t) {
              if (p) ++fp, colour = {255, 0, 255}, paint = true;
            } else {
              int d = 0;
              for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(a[3 * px + c] - b[3 * px + c]));
              ++f.truth;
              for (size_t i = 0; i < std::size(kTaus); ++i) f.visible[i] += d >= kTaus[i];
              const bool vis = d >= tau;
              if (vis) {
                p ? ++f.tp_vis : ++f.fn_vis;
                colour = p ? cv::Vec3b(0, 200, 0) : cv::Vec3b(0, 140, 255);
              } else {
                p ? ++f.tp_invis : ++f.fn_invis;
                colour = p ? cv::Vec3b(255, 80, 0) : cv::Vec3b(0, 0, 255);
              }
              paint = true;
              tp += p;
              tp_restricted += p && vis;
            }
            if (paint && !picture.empty()) picture.at<cv::Vec3b>(y, x) = colour;
          }
        }
        f.fp = fp;
        const double vis = f.tp_vis + f.fn_vis;
        const double share = f.truth > 0 ? vis / f.truth : NAN;
        if (f.truth >= kMinDamageFraction * w * h) {
          f.scored = 1;
          f.visible_share = share;
          f.recall = tp / f.truth;
          f.recall_vis = vis > 0 ? tp_restricted / vis : 0;
          // FP over the visible truth: the error if the invisible damage were not damage (its
          // detections then count as false).
          f.error_vis = vis > 0 ? (fp + f.tp_invis) / vis : 0;
        }
        tally.Add(f);
        // The ground pixel at the picture's centre: distance along the optical axis to the slab
        // over the focal length.
        const Pose world_from_cam = s.cam_from_world.inverse();
        const Eigen::Vector3d axis = world_from_cam.linear().col(2);
        const double ground_px_mm = -world_from_cam.translation().z() / axis.z() / s.intrinsics.fx;
        if (f.scored) by_ground_px.push_back({ground_px_mm, f.recall, f.visible_share});
        if (!picture.empty()) {
          std::printf(
              "  %s %zu: ground pixel %.2f mm, %.0f true px, visible %.1f %%, recall %.1f %%, "
              "error %.1f %%\n",
              surface, n, ground_px_mm, f.truth, 100 * share,
              f.truth > 0 ? 100 * tp / f.truth : NAN, f.truth > 0 ? 100 * fp / f.truth : NAN);
          char name[64];
          std::snprintf(name, sizeof(name), "%s_%04zu.png", surface, n);
          cv::imwrite((out / name).string(), picture);
        }
      }
      tally.Print(surface);
      all.Add(tally);
    }
    all.Print("all");
    // Mean recall per scored image by the size of the ground pixel at the picture's centre.
    std::printf("\nground pixel (mm)  scored  mean recall  mean visible\n");
    const double edges[] = {0, 0.25, 0.35, 0.5, 1e9};
    for (size_t b = 0; b + 1 < std::size(edges); ++b) {
      double r = 0, v = 0;
      int count = 0;
      for (const auto& [g, recall, visible] : by_ground_px) {
        if (g < edges[b] || g >= edges[b + 1]) continue;
        r += recall, v += visible, ++count;
      }
      char label[32];
      if (b + 2 == std::size(edges)) {
        std::snprintf(label, sizeof(label), ">= %.2f", edges[b]);
      } else {
        std::snprintf(label, sizeof(label), "%.2f-%.2f", edges[b], edges[b + 1]);
      }
      std::printf("%-17s %7d %11.1f%% %12.1f%%\n", label, count, count ? 100 * r / count : NAN,
                  count ? 100 * v / count : NAN);
    }
    std::printf(
        "\nvis>=L: share of the true damage pixels whose clean picture the spalls change by at "
        "least L grey levels; mean vis: its mean per scored image at tau; R vis / R invis: the "
        "model's recall on visible / invisible damage; FN invis: the invisible share of its "
        "misses; mean R: mean recall per image; mean Rv / Ev: mean recall and error per image "
        "with only the visible damage as truth\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "visibility_eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
