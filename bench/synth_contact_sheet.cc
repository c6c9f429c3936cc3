// synth_contact_sheet OUT.png [SEED...]: one row per seed (surfaces cycling sidewalk, parking,
// jpcp): a middle frame of the sweep, the same frame with its mask in red, and a top view of the
// joint's lit texture (observed 500 mm, damage outlined), to look at realism.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "synth/camera_effects.h"
#include "synth/renderer.h"
#include "synth/synth.h"

using namespace jointdq::synth;

namespace {

cv::Mat ToBgr(const std::vector<std::uint8_t>& rgb, int w, int h) {
  cv::Mat img(h, w, CV_8UC3, const_cast<std::uint8_t*>(rgb.data())), bgr;
  cv::cvtColor(img, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

cv::Mat TopView(const Scene& s, int out_w) {
  const Box2 box = s.spec.mesh_box;
  const double mm_per_px = box.width() / out_w;
  const int out_h = static_cast<int>(box.height() / mm_per_px);
  cv::Mat img(out_h, out_w, CV_8UC3);
  for (int r = 0; r < out_h; ++r) {
    for (int c = 0; c < out_w; ++c) {
      const double x = box.x0 + (c + 0.5) * mm_per_px, y = box.y1 - (r + 0.5) * mm_per_px;
      const int i = std::clamp(static_cast<int>((x - s.x0_mm) / s.cell_mm), 0, s.nx - 1);
      const int j = std::clamp(static_cast<int>((y - s.y0_mm) / s.cell_mm), 0, s.ny - 1);
      const size_t v = s.Index(i, j);
      const Rgb lit = s.lit[v] * 0.25f;
      auto enc = [](float c) {
        c = std::clamp(c, 0.0f, 1.0f);
        return static_cast<std::uint8_t>(
            255 * (c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1 / 2.4f) - 0.055f));
      };
      cv::Vec3b px(enc(lit.z()), enc(lit.y()), enc(lit.x()));
      if (s.label[v] == kLabelDamage) {
        // Outline damage: mark vertices next to non-damage.
        bool edge = false;
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            const int ii = std::clamp(i + di * 2, 0, s.nx - 1),
                      jj = std::clamp(j + dj * 2, 0, s.ny - 1);
            edge = edge || s.label[s.Index(ii, jj)] != kLabelDamage;
          }
        }
        if (edge) px = cv::Vec3b(0, 0, 255);
      }
      img.at<cv::Vec3b>(r, c) = px;
    }
  }
  return img;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: synth_contact_sheet OUT.png [SEED...]\n");
    return 2;
  }
  std::vector<int> seeds;
  for (int a = 2; a < argc; ++a) seeds.push_back(std::atoi(argv[a]));
  if (seeds.empty()) seeds = {1, 2, 3};
  const char* surfaces[] = {"sidewalk", "parking", "jpcp"};
  const int w = 640, h = 360;
  std::vector<cv::Mat> rows;
  for (size_t n = 0; n < seeds.size(); ++n) {
    SynthOptions o;
    o.out_dir = "unused";
    o.seed = seeds[n];
    o.surface = ParseSurfaceChoice(surfaces[n % 3]);
    o.frames = 9;
    o.width = 1280;
    o.height = 720;
    o.markers = n % 2 == 1;
    const SweepSetup s = MakeSweep(o);
    const size_t k = s.poses.size() / 2;
    const RenderedFrame f = Render(s.scene, s.intrinsics, s.poses[k]);
    cv::Mat frame = ToBgr(ApplyCameraEffects(f, s.effects[k]), f.width, f.height);
    cv::Mat overlay = frame.clone();
    for (int r = 0; r < f.height; ++r) {
      for (int c = 0; c < f.width; ++c) {
        if (f.mask[static_cast<size_t>(r) * f.width + c]) {
          cv::Vec3b& p = overlay.at<cv::Vec3b>(r, c);
          p = cv::Vec3b(p[0] / 3, p[1] / 3, 170 + p[2] / 3);
        }
      }
    }
    cv::resize(frame, frame, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    cv::resize(overlay, overlay, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    cv::Mat top = TopView(s.scene, w);
    cv::Mat top_fit(h, w, CV_8UC3, cv::Scalar(40, 40, 40));
    cv::Mat top_scaled;
    const double scale = std::min(1.0, static_cast<double>(h) / top.rows);
    cv::resize(top, top_scaled, cv::Size(), scale, scale, cv::INTER_AREA);
    top_scaled.copyTo(top_fit(cv::Rect(0, 0, top_scaled.cols, top_scaled.rows)));
    const std::string label = std::string(surfaces[n % 3]) + " seed " + std::to_string(seeds[n]) +
                              (s.scene.spec.lighting.overcast ? " overcast" : " sun") +
                              (s.scene.spec.lighting.wet ? " wet" : "");
    cv::putText(frame, label, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(0, 255, 255), 2);
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{frame, overlay, top_fit}, row);
    rows.push_back(row);
  }
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  cv::imwrite(argv[1], sheet);
  return 0;
}
