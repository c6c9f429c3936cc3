// validate_eval: the paper's Tables 2 and 3 for `jointdq run` against synthetic ground truth.
//
//   validate_eval SYNTH_DIR REPORT_DIR [SYNTH_DIR REPORT_DIR ...] [--json OUT.json]
//   validate_eval paint-truth SYNTH_DIR REPORT_DIR
//       replaces the report's colour-masked frames and probabilities by the true masks and
//       marks its reconstruct stage unfinished, so `jointdq run` on it again measures what the
//       3D stage alone loses with a perfect 2D segmentation.
//
// For each joint: the report's mesh (REPORT_DIR/reconstruction/mesh.ply, slab frame, mm) is
// brought into the truth's frame by the similarity that maps the markers' reconstructed corners
// (REPORT_DIR/reconstruction/recon.json) onto their true corners (SYNTH_DIR/scene.json), by tag
// id; without two matched markers, by the one that maps the reconstructed cameras onto the true
// ones (frame k of the report is frame k of the video). A rigid ICP of the surfaces refines it.
// Then damage is compared with SYNTH_DIR/gt_mesh.ply by label transfer on the slab plane: a
// damaged face of one mesh counts, with its 3D area, as matched when the other mesh's surface at
// the same (x, y) is damaged (both are height fields over the slab plane; rasterised at 0.2 mm).
//   recall = matched true damage area / true damage area
//   error  = unmatched measured damage area / true damage area   (the paper's FP / GT)
// at red thresholds 190, 210, 230, 250 and for the fused probability, with the JDI each gives
// against the true JDI, per joint and per surface (Table 2), then time per stage (Table 3).
//
// VALIDATE_DIFF_PNG=1 adds diagnostics per joint: REPORT_DIR/validate_diff.png (top-down, green
// found, red missed, blue false), recall of steep and flat true damage, the true damage's signed
// distance to the mesh, 3D / top-down area of the damaged faces, where the damaged 3D area lies
// (over the sawcut groove or on the slab, steep or flat; truth and measured), the roughness of
// the true damage by scale (area factor over 0.8 to 8 mm baselines) with the height error there,
// and the label IoU and relief |dz| for shifts along the joint, the measured damage outside the
// truth's extent (the synthetic joints have damage only inside it).
// VALIDATE_PROB_SWEEP=1 scores the fused probability at minimum probabilities 0.2-0.8, and
// VALIDATE_HYSTERESIS=1 the red faces at t = 230 grown over the connected faces that the fused
// probability marks at 0.2-0.5.
// VALIDATE_GROW_DEPTH_MM, VALIDATE_GROW_MARGIN_MM, VALIDATE_GROOVE_RIM_MM and
// VALIDATE_GROOVE_MAX_HEIGHT_MM (with a 1 mm margin) override the report's depression growth,
// groove rim and the height above the slab over which a surface at the groove is groove;
// VALIDATE_WINDOW=markers gives reports from before the window along the joint the default
// one (500 mm centred on the markers).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Geometry>

#include "io/ply_reader.h"
#include "metrics/surface_distance.h"
#include "quantify/quantify.h"
#include "reconstruct/geometry.h"

namespace fs = std::filesystem;
using jointdq::ColoredMesh;
using namespace jointdq::reconstruct;

namespace {

constexpr double kCellMm = 0.2;
const int kThresholds[] = {190, 210, 230, 250};

// A JSON file, or an error naming it (missing, unreadable or not JSON).
nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": missing or unreadable");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path.string() + ": not valid JSON (" + e.what() + ")");
  }
}

Pose PoseFromJson(const nlohmann::json& rows) {
  Pose p;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) p.matrix()(r, c) = rows[r][c].get<double>();
  }
  return p;
}

// Cameras (centre + a point 100 mm along the optical axis) of the report onto the truth's.
Similarity3 AlignReportToTruth(const nlohmann::json& cams, const nlohmann::json& scene) {
  std::vector<Eigen::Vector3d> got, truth;
  const auto& frames = scene["frames"];
  for (const auto& f : cams["frames"]) {
    const std::string stem = fs::path(f["image"].get<std::string>()).stem().string();
    const size_t k = std::stoul(stem);
    if (k >= frames.size()) continue;
    const Pose a = PoseFromJson(f["cam_from_world"]);
    const Pose b = PoseFromJson(frames[k]["cam_from_world"]);
    got.push_back(CameraCenter(a));
    truth.push_back(CameraCenter(b));
  }
  const Similarity3 s0 = EstimateSimilarity(got, truth);
  size_t i = 0;
  std::vector<Eigen::Vector3d> got_ax = got, truth_ax = truth;
  for (const auto& f : cams["frames"]) {
    const size_t k = std::stoul(fs::path(f["image"].get<std::string>()).stem().string());
    if (k >= frames.size()) continue;
    const Pose a = PoseFromJson(f["cam_from_world"]);
    const Pose b = PoseFromJson(frames[k]["cam_from_world"]);
    got_ax.push_back(got[i] + (100 / s0.scale) * a.linear().row(2).transpose());
    truth_ax.push_back(truth[i] + 100 * b.linear().row(2).transpose());
    ++i;
  }
  const Similarity3 s = EstimateSimilarity(got_ax, truth_ax);
  double ss = 0;
  for (size_t k = 0; k < got.size(); ++k) ss += (s.Apply(got[k]) - truth[k]).squaredNorm();
  std::fprintf(stderr, "cameras: %zu, RMS after similarity %.3f mm, scale %.5f\n", got.size(),
               std::sqrt(ss / got.size()), s.scale);
  return s;
}

// The markers' corners the report reconstructed (recon.json, slab frame) onto their true
// corners (scene.json), matched by tag id: a registration on the slab itself. The cameras are
// 300-800 mm above it, so a 0.5 deg rotation error of the camera fit moves the slab by ~4 mm
// along the sweep, which the surface ICP cannot take back (the slab is flat along the joint).
// Empty when fewer than two markers match.
std::optional<Similarity3> AlignMarkersToTruth(const nlohmann::json& recon,
                                               const nlohmann::json& scene) {
  std::map<int, nlohmann::json> truth_by_id;
  for (const auto& m : scene.value("markers", nlohmann::json::array())) {
    truth_by_id[m["id"].get<int>()] = m["corners_world"];
  }
  std::vector<Eigen::Vector3d> got, truth;
  int markers = 0;
  for (const auto& m : recon.value("markers", nlohmann::json::array())) {
    const auto it = truth_by_id.find(m["id"].get<int>());
    if (it == truth_by_id.end() || m["corners_world"].size() != 4) continue;
    ++markers;
    for (int c = 0; c < 4; ++c) {
      const auto& a = m["corners_world"][c];
      const auto& b = it->second[c];
      got.emplace_back(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
      truth.emplace_back(b[0].get<double>(), b[1].get<double>(), b[2].get<double>());
    }
  }
  if (markers < 2) return std::nullopt;
  const Similarity3 s = EstimateSimilarity(got, truth);
  double ss = 0;
  for (size_t k = 0; k < got.size(); ++k) ss += (s.Apply(got[k]) - truth[k]).squaredNorm();
  std::fprintf(stderr, "markers: %d, corner RMS after similarity %.3f mm, scale %.5f\n", markers,
               std::sqrt(ss / got.size()), s.scale);
  return s;
}

// Top-down label grid of a mesh's damaged faces: 1 = damaged surface, 0 = surface, 255 = none.
struct LabelGrid {
  double x0 = 0, y0 = 0;
  int w = 0, h = 0;
  std::vector<std::uint8_t> label;
  std::uint8_t At(double x, double y) const {
    const int i = static_cast<int>(std::floor((x - x0) / kCellMm));
    const int j = static_cast<int>(std::floor((y - y0) / kCellMm));
    if (i < 0 || j < 0 || i >= w || j >= h) return 255;
    return label[static_cast<size_t>(j) * w + i];
  }
};

// Calls visit(k, w0, w1, w2) for each cell k of `g` whose centre lies in the triangle (a, b, c)
// seen from above, with the centre's barycentric weights.
template <typename Visit>
void ForEachCellInTriangle(const LabelGrid& g, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                           const Eigen::Vector2d& c, Visit&& visit) {
  const double area = (b - a).x() * (c - a).y() - (c - a).x() * (b - a).y();
  if (std::abs(area) < 1e-12) return;
  auto cell = [](double v, double v0) { return static_cast<int>(std::floor((v - v0) / kCellMm)); };
  const int i0 = std::max(0, cell(std::min({a.x(), b.x(), c.x()}), g.x0));
  const int i1 = std::min(g.w - 1, cell(std::max({a.x(), b.x(), c.x()}), g.x0));
  const int j0 = std::max(0, cell(std::min({a.y(), b.y(), c.y()}), g.y0));
  const int j1 = std::min(g.h - 1, cell(std::max({a.y(), b.y(), c.y()}), g.y0));
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const Eigen::Vector2d p(g.x0 + (i + 0.5) * kCellMm, g.y0 + (j + 0.5) * kCellMm);
      const double w0 = ((b - p).x() * (c - p).y() - (c - p).x() * (b - p).y()) / area;
      const double w1 = ((c - p).x() * (a - p).y() - (a - p).x() * (c - p).y()) / area;
      const double w2 = 1 - w0 - w1;
      if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
      visit(static_cast<size_t>(j) * g.w + i, w0, w1, w2);
    }
  }
}

LabelGrid Rasterize(const ColoredMesh& mesh, const std::vector<std::uint8_t>& damaged,
                    const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  LabelGrid g;
  g.x0 = lo.x();
  g.y0 = lo.y();
  g.w = static_cast<int>(std::ceil((hi.x() - lo.x()) / kCellMm)) + 1;
  g.h = static_cast<int>(std::ceil((hi.y() - lo.y()) / kCellMm)) + 1;
  g.label.assign(static_cast<size_t>(g.w) * g.h, 255);
  // Undamaged faces first, damaged faces over them.
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      if ((damaged[f] != 0) != (pass == 1)) continue;
      const auto& t = mesh.triangles[f];
      ForEachCellInTriangle(g, mesh.positions[t[0]].head<2>(), mesh.positions[t[1]].head<2>(),
                            mesh.positions[t[2]].head<2>(), [&](size_t k, double, double, double) {
                              g.label[k] = static_cast<std::uint8_t>(pass);
                            });
    }
  }
  return g;
}

// A per-vertex value per 0.2 mm cell (NaN where the mesh has no face), barycentric in each face.
template <typename ValueOf>
std::vector<float> RasterizeVertexValue(const ColoredMesh& mesh, const LabelGrid& like,
                                        ValueOf value_of) {
  std::vector<float> out(like.label.size(), std::numeric_limits<float>::quiet_NaN());
  for (const auto& t : mesh.triangles) {
    const double a = value_of(t[0]), b = value_of(t[1]), c = value_of(t[2]);
    ForEachCellInTriangle(like, mesh.positions[t[0]].head<2>(), mesh.positions[t[1]].head<2>(),
                          mesh.positions[t[2]].head<2>(),
                          [&](size_t k, double w0, double w1, double w2) {
                            out[k] = static_cast<float>(w0 * a + w1 * b + w2 * c);
                          });
  }
  return out;
}

// Surface height per 0.2 mm cell (NaN where the mesh has no face), barycentric in each face.
std::vector<float> RasterizeHeight(const ColoredMesh& mesh, const LabelGrid& like) {
  return RasterizeVertexValue(mesh, like, [&](std::uint32_t v) { return mesh.positions[v].z(); });
}

// Diagnostic: how far along the joint (x) the measured labels and the measured relief sit from
// the truth. For shifts dx of the measured grids, the damage IoU and the mean height
// difference over the truth's relief (|z| > 1 mm); a label offset that the geometry does not
// share points at the colour pass, one that both share at the registration.
void PrintShiftProfile(const LabelGrid& gt, const std::vector<float>& gt_z, const LabelGrid& pred,
                       const std::vector<float>& pred_z) {
  std::fprintf(stderr, "shift along x (mm): damage IoU | mean |dz| on relief (mm)\n");
  double best_iou = -1, best_iou_dx = 0, best_dz = 1e30, best_dz_dx = 0;
  for (int s = -50; s <= 50; s += 2) {
    const double dx = s * kCellMm;
    double inter = 0, uni = 0, dz = 0, n = 0;
    for (int j = 0; j < gt.h; ++j) {
      for (int i = 0; i < gt.w; ++i) {
        const int ip = i + s;  // measured cell at x + dx
        if (ip < 0 || ip >= gt.w) continue;
        const size_t k = static_cast<size_t>(j) * gt.w + i, kp = static_cast<size_t>(j) * gt.w + ip;
        const bool g = gt.label[k] == 1, q = pred.label[kp] == 1;
        inter += g && q;
        uni += g || q;
        if (!std::isnan(gt_z[k]) && std::abs(gt_z[k]) > 1 && !std::isnan(pred_z[kp])) {
          dz += std::abs(gt_z[k] - pred_z[kp]);
          ++n;
        }
      }
    }
    const double iou = uni > 0 ? inter / uni : 0, mdz = n > 0 ? dz / n : 0;
    std::fprintf(stderr, "  dx %+5.1f: IoU %.3f | %.3f\n", dx, iou, mdz);
    if (iou > best_iou) best_iou = iou, best_iou_dx = dx;
    if (n > 0 && mdz < best_dz) best_dz = mdz, best_dz_dx = dx;
  }
  std::fprintf(stderr,
               "best label shift %+.1f mm (IoU %.3f), best relief shift %+.1f mm (%.3f mm)\n",
               best_iou_dx, best_iou, best_dz_dx, best_dz);
}

struct Score {
  double recall = 0, error = 0, area = 0, jdi = 0;
  double truth = 0;  // the true damaged area the recall and error are shares of, mm2
};

// Damaged faces of `a` (3D area) whose (x, y) is damaged in `other`.
double MatchedArea(const ColoredMesh& a, const std::vector<std::uint8_t>& damaged,
                   const LabelGrid& other, double* total) {
  double matched = 0;
  *total = 0;
  for (size_t f = 0; f < a.triangles.size(); ++f) {
    if (!damaged[f]) continue;
    const auto& t = a.triangles[f];
    const double area = jointdq::TriangleArea(a, t);
    const Eigen::Vector3d c = (a.positions[t[0]] + a.positions[t[1]] + a.positions[t[2]]) / 3;
    *total += area;
    if (other.At(c.x(), c.y()) == 1) matched += area;
  }
  return matched;
}

struct JointResult {
  std::string name, surface;
  double truth_area = 0, truth_jdi = 0;
  std::map<std::string, Score> by_rule;  // "190".."250", "fused"
  bool truth_ok = true, decided_ok = true;
  double decided_jdi = 0;
  std::map<std::string, double> timings;
  int frames = 0, registered = 0;
};

JointResult Evaluate(const fs::path& synth, const fs::path& report_dir) {
  JointResult r;
  r.name = synth.filename().string();
  const nlohmann::json scene = ReadJson(synth / "scene.json");
  const nlohmann::json report = ReadJson(report_dir / "report.json");
  const nlohmann::json cams = ReadJson(report_dir / "reconstruction" / "cameras.json");
  r.surface = scene.value("surface", "?");
  r.truth_area = scene["ground_truth"]["damage_area_mm2"].get<double>();
  r.truth_jdi = scene["ground_truth"]["jdi_percent"].get<double>();
  r.truth_ok = r.truth_jdi < report["accept_below_percent"].get<double>();
  r.decided_ok = report["acceptable"].get<bool>();
  r.decided_jdi = report["jdi_percent"].get<double>();
  for (const auto& [k, v] : report["timings_s"].items()) r.timings[k] = v.get<double>();
  r.frames = report["frames_used"].get<int>();
  r.registered = report["frames_registered"].get<int>();

  const ColoredMesh gt = jointdq::ReadPly(synth / "gt_mesh.ply");
  jointdq::QuantifyOptions qo;
  const std::vector<std::uint8_t> gt_damage = jointdq::Quantify(gt, qo).face_is_damage;
  ColoredMesh mesh = jointdq::ReadPly(report_dir / "reconstruction" / "mesh.ply");
  // The report's marker exclusion, in the report's frame (before the alignment).
  const nlohmann::json recon = ReadJson(report_dir / "reconstruction" / "recon.json");
  std::vector<std::array<Eigen::Vector2d, 4>> excluded;
  const double exclusion = report["markers_excluded"].value("scale", 1.4);
  for (const auto& m : recon["markers"]) {
    std::array<Eigen::Vector2d, 4> q;
    for (int c = 0; c < 4; ++c) {
      q[c] = Eigen::Vector2d(m["corners_world"][c][0].get<double>(),
                             m["corners_world"][c][1].get<double>());
    }
    excluded.push_back(jointdq::ScaleQuad(q, exclusion));
  }
  // The report's window along the joint (report.json "window"; older reports: none).
  // VALIDATE_WINDOW=markers gives older reports the default one: L = 500 mm centred on the
  // markers.
  double window_from = -std::numeric_limits<double>::infinity(), window_to = -window_from;
  if (report.contains("window") && report["window"]["x_from_mm"].is_number()) {
    window_from = report["window"]["x_from_mm"].get<double>();
    window_to = report["window"]["x_to_mm"].get<double>();
  } else if (std::getenv("VALIDATE_WINDOW") && !recon["markers"].empty()) {
    double sum_x = 0;
    int n = 0;
    for (const auto& m : recon["markers"]) {
      for (int c = 0; c < 4; ++c, ++n) sum_x += m["corners_world"][c][0].get<double>();
    }
    window_from = sum_x / n - 250;
    window_to = sum_x / n + 250;
  }
  // The report's sawcut groove exclusion, when it made one.
  double groove_width =
      report.value("groove_excluded", nlohmann::json::object()).value("width_mm", 0.0);
  if (const char* env = std::getenv("VALIDATE_GROOVE_WIDTH_MM")) groove_width = std::atof(env);
  // The report's depression growth (VALIDATE_GROW_DEPTH_MM overrides its depth; 0: off).
  const nlohmann::json growth = report.value("depression_growth", nlohmann::json::object());
  double grow_depth = growth.value("depth_mm", 0.0);
  if (const char* env = std::getenv("VALIDATE_GROW_DEPTH_MM")) grow_depth = std::atof(env);
  const nlohmann::json groove = report.value("groove_excluded", nlohmann::json::object());
  auto options = [&] {
    jointdq::QuantifyOptions o;
    o.excluded_quads = excluded;
    o.groove_width_mm = groove_width;
    // Reports from before the groove's rim rule (no "rim_mm"): a rim as wide as the groove's
    // half width reproduces them.
    o.groove_rim_mm = groove.value("rim_mm", 0.5 * groove_width);
    if (const char* env = std::getenv("VALIDATE_GROOVE_RIM_MM")) o.groove_rim_mm = std::atof(env);
    // Reports from before the rule for surfaces above the slab at the groove: none.
    o.groove_max_height_mm = groove.value("max_height_mm", 0.0);
    o.groove_height_margin_mm = groove.value("height_margin_mm", 0.0);
    if (const char* env = std::getenv("VALIDATE_GROOVE_MAX_HEIGHT_MM")) {
      o.groove_max_height_mm = std::atof(env);
      o.groove_height_margin_mm = 1.0;
    }
    if (const char* env = std::getenv("VALIDATE_GROOVE_HEIGHT_MARGIN_MM")) {
      o.groove_height_margin_mm = std::atof(env);
    }
    o.window_x_from = window_from;
    o.window_x_to = window_to;
    o.grow_depth_mm = groove_width > 0 ? grow_depth : 0.0;
    o.grow_groove_margin_mm = growth.value("groove_margin_mm", o.grow_groove_margin_mm);
    if (const char* env = std::getenv("VALIDATE_GROW_MARGIN_MM")) {
      o.grow_groove_margin_mm = std::atof(env);
    }
    return o;
  };
  auto damaged_at = [&](jointdq::QuantifyOptions o) {
    return jointdq::Quantify(mesh, o).face_is_damage;
  };
  std::map<std::string, std::vector<std::uint8_t>> damage;
  for (int t : kThresholds) {
    jointdq::QuantifyOptions o = options();
    o.threshold = t;
    damage[std::to_string(t)] = damaged_at(o);
  }
  if (!mesh.damage.empty()) {
    jointdq::QuantifyOptions o = options();
    o.rule = jointdq::DamageRule::kProbability;
    damage["fused"] = damaged_at(o);
  }
  // The fused probability's threshold: recall / error / JDI at several minimum probabilities.
  std::vector<std::pair<double, std::vector<std::uint8_t>>> prob_sweep;
  if (std::getenv("VALIDATE_PROB_SWEEP") && !mesh.damage.empty()) {
    for (double p : {0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8}) {
      jointdq::QuantifyOptions o = options();
      o.rule = jointdq::DamageRule::kProbability;
      o.min_probability = p;
      prob_sweep.emplace_back(p, damaged_at(o));
    }
  }
  // Hysteresis in 3D: the red faces at t = 230, grown over the edge-connected faces that the
  // fused probability marks at a lower minimum (exclusions kept).
  if (std::getenv("VALIDATE_HYSTERESIS") && !mesh.damage.empty()) {
    std::map<std::pair<int, int>, std::vector<int>> by_edge;
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      const auto& t = mesh.triangles[f];
      for (int e = 0; e < 3; ++e) {
        const int a = static_cast<int>(t[e]), b = static_cast<int>(t[(e + 1) % 3]);
        by_edge[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(f));
      }
    }
    std::vector<std::vector<int>> neighbours(mesh.triangles.size());
    for (const auto& [edge, faces] : by_edge) {
      for (int f : faces) {
        for (int g : faces) {
          if (f != g) neighbours[f].push_back(g);
        }
      }
    }
    for (double p : {0.2, 0.3, 0.4, 0.5}) {
      jointdq::QuantifyOptions o = options();
      o.rule = jointdq::DamageRule::kProbability;
      o.min_probability = p;
      const std::vector<std::uint8_t> low = damaged_at(o);
      std::vector<std::uint8_t> grown = damage.at("230");
      std::vector<int> stack;
      for (size_t f = 0; f < grown.size(); ++f) {
        if (grown[f]) stack.push_back(static_cast<int>(f));
      }
      while (!stack.empty()) {
        const int f = stack.back();
        stack.pop_back();
        for (int g : neighbours[f]) {
          if (!grown[g] && low[g]) {
            grown[g] = 1;
            stack.push_back(g);
          }
        }
      }
      prob_sweep.emplace_back(-p, std::move(grown));  // printed as hysteresis below
    }
  }
  const Similarity3 s_cams = AlignReportToTruth(cams, scene);
  const std::optional<Similarity3> s_markers = AlignMarkersToTruth(recon, scene);
  const Similarity3 s = s_markers ? *s_markers : s_cams;
  Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
  for (const auto& p : gt.positions) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  std::vector<double> report_y;  // each vertex's y in the report's frame (groove profile below)
  if (std::getenv("VALIDATE_GROOVE_PROFILE")) {
    for (const auto& p : mesh.positions) report_y.push_back(p.y());
  }
  for (auto& p : mesh.positions) p = s.Apply(p);
  {
    // Geometric refinement (ICP, rigid, on the surfaces only): a 0.05 deg error of the camera
    // fit tilts the slab by 0.4 mm at the cameras' height, which the damage labels would
    // otherwise count as misplaced damage.
    const jointdq::MeshDistance to_gt(gt, 3.0);
    const double inset = 5.0;
    for (int it = 0; it < 8; ++it) {
      Eigen::Matrix3Xd src(3, 0), dst(3, 0);
      std::vector<Eigen::Vector3d> a, b;
      for (size_t v = 0; v < mesh.positions.size(); v += 7) {
        const Eigen::Vector3d& p = mesh.positions[v];
        if (p.x() < lo.x() + inset || p.x() > hi.x() - inset || p.y() < lo.y() + inset ||
            p.y() > hi.y() - inset) {
          continue;
        }
        const Eigen::Vector3d q = to_gt.ClosestPoint(p);
        if (q == p || (q - p).norm() > 2.0) continue;
        a.push_back(p);
        b.push_back(q);
      }
      if (a.size() < 100) break;
      src.resize(3, static_cast<long>(a.size()));
      dst.resize(3, static_cast<long>(a.size()));
      for (size_t k = 0; k < a.size(); ++k) {
        src.col(static_cast<long>(k)) = a[k];
        dst.col(static_cast<long>(k)) = b[k];
      }
      const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
      for (auto& p : mesh.positions) p = T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
      if (it == 7) {
        std::fprintf(stderr, "ICP: %zu pairs, last step %.3f mm\n", a.size(),
                     T.topRightCorner<3, 1>().norm());
      }
    }
  }
  const LabelGrid gt_grid = Rasterize(gt, gt_damage, lo, hi);

  auto score = [&](const std::vector<std::uint8_t>& damaged) {
    Score sc;
    const LabelGrid grid = Rasterize(mesh, damaged, lo, hi);
    double gt_total = 0, pred_total = 0;
    const double gt_matched = MatchedArea(gt, gt_damage, grid, &gt_total);
    const double pred_matched = MatchedArea(mesh, damaged, gt_grid, &pred_total);
    // Areas in the truth's mm (the similarity's scale is ~1; pred area uses aligned positions).
    sc.recall = gt_total > 0 ? gt_matched / gt_total : 1;
    sc.error = gt_total > 0 ? (pred_total - pred_matched) / gt_total : 0;
    sc.area = pred_total;
    sc.truth = gt_total;
    sc.jdi = jointdq::JdiPercent(pred_total, 500, 25);
    return sc;
  };
  // The report's own areas are in its mm; scoring uses the aligned mesh (same within the scale
  // error), so JDI here is recomputed on the aligned mesh; the report's JDI is printed too.
  for (const auto& [rule, d] : damage) r.by_rule[rule] = score(d);
  for (const auto& [p, d] : prob_sweep) {
    {
      const Score sc = score(d);
      std::fprintf(stderr, "%s %s%.1f: recall %.1f %% error %.1f %% JDI %.2f (true %.2f)\n",
                   r.name.c_str(), p < 0 ? "red 230 grown over p>=" : "p>=", std::abs(p),
                   100 * sc.recall, 100 * sc.error, sc.jdi, r.truth_jdi);
    }
  }
  if (!report_y.empty()) {
    // The sawcut groove's cross-section in the truth's frame: per 0.25 mm across the joint, the
    // share of each mesh's vertices more than 1.5 mm below the slab (DetectJointLine's rim at
    // depth 3 mm) and their median height, and where the report put y = 0.
    constexpr double kBin = 0.25, kReach = 10;
    const int bins = static_cast<int>(2 * kReach / kBin);
    std::vector<double> median_gt, median_mesh;
    auto profile = [&](const jointdq::ColoredMesh& m, std::vector<double>& median) {
      std::vector<double> in(static_cast<size_t>(bins), 0), all(in.size(), 0);
      std::vector<std::vector<double>> z(in.size());
      for (const auto& p : m.positions) {
        if (p.x() < lo.x() + 5 || p.x() > hi.x() - 5) continue;
        const int b = static_cast<int>(std::floor((p.y() + kReach) / kBin));
        if (b < 0 || b >= bins) continue;
        all[static_cast<size_t>(b)] += 1;
        in[static_cast<size_t>(b)] += p.z() < -1.5;
        z[static_cast<size_t>(b)].push_back(p.z());
      }
      median.assign(in.size(), std::nan(""));
      for (size_t b = 0; b < in.size(); ++b) {
        in[b] /= std::max(1.0, all[b]);
        if (z[b].empty()) continue;
        std::nth_element(z[b].begin(), z[b].begin() + z[b].size() / 2, z[b].end());
        median[b] = z[b][z[b].size() / 2];
      }
      return in;
    };
    const std::vector<double> p_gt = profile(gt, median_gt), p_mesh = profile(mesh, median_mesh);
    double y0 = 0;
    int n0 = 0;
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
      if (std::abs(report_y[v]) < 0.05) {
        y0 += mesh.positions[v].y();
        ++n0;
      }
    }
    std::fprintf(stderr, "groove profile: the report's y = 0 lies at y = %.2f mm (truth frame)\n",
                 n0 > 0 ? y0 / n0 : 0.0);
    for (int b = 0; b < bins; ++b) {
      const size_t k = static_cast<size_t>(b);
      std::fprintf(stderr,
                   "groove profile y %6.2f truth %.2f report %.2f  median z truth %6.2f report "
                   "%6.2f\n",
                   -kReach + (b + 0.5) * kBin, p_gt[k], p_mesh[k], median_gt[k], median_mesh[k]);
    }
  }
  // Surface heights of both meshes on the truth's grid, for the diagnostics below.
  std::vector<float> gt_z, mesh_z;
  if (std::getenv("VALIDATE_DIFF_PNG")) {
    gt_z = RasterizeHeight(gt, gt_grid);
    mesh_z = RasterizeHeight(mesh, gt_grid);
  }
  if (std::getenv("VALIDATE_DIFF_PNG")) {
    double outside = 0;
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      if (!damage.at("230")[f]) continue;
      const auto& t = mesh.triangles[f];
      const Eigen::Vector3d c =
          (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3;
      if (c.x() < lo.x() || c.x() > hi.x() || c.y() < lo.y() || c.y() > hi.y()) {
        outside += jointdq::TriangleArea(mesh, t);
      }
    }
    std::fprintf(stderr, "measured damage outside the truth's extent: %.0f mm2\n", outside);
  }
  if (std::getenv("VALIDATE_DIFF_PNG")) {
    // Recall by steepness of the true damaged faces, and pred holes under true damage.
    const LabelGrid pred = Rasterize(mesh, damage.at("230"), lo, hi);
    double a_steep = 0, m_steep = 0, a_flat = 0, m_flat = 0, hole = 0;
    for (size_t f = 0; f < gt.triangles.size(); ++f) {
      if (!gt_damage[f]) continue;
      const auto& t = gt.triangles[f];
      const Eigen::Vector3d n =
          (gt.positions[t[1]] - gt.positions[t[0]]).cross(gt.positions[t[2]] - gt.positions[t[0]]);
      const double area = 0.5 * n.norm();
      const Eigen::Vector3d c = (gt.positions[t[0]] + gt.positions[t[1]] + gt.positions[t[2]]) / 3;
      const int q = pred.At(c.x(), c.y());
      const bool steep = std::abs(n.z()) < 0.5 * n.norm();
      (steep ? a_steep : a_flat) += area;
      if (q == 1) (steep ? m_steep : m_flat) += area;
      if (q == 255) hole += area;
      (void)c;
    }
    {
      const jointdq::MeshDistance to_pred(mesh, 10.0);
      std::vector<double> d;
      for (size_t f = 0; f < gt.triangles.size(); f += 1) {
        if (!gt_damage[f]) continue;
        const auto& t = gt.triangles[f];
        const Eigen::Vector3d c =
            (gt.positions[t[0]] + gt.positions[t[1]] + gt.positions[t[2]]) / 3;
        const Eigen::Vector3d q = to_pred.ClosestPoint(c);
        d.push_back((q - c).norm() * ((q - c).z() >= 0 ? 1 : -1));
      }
      std::sort(d.begin(), d.end());
      if (!d.empty()) {
        std::fprintf(stderr,
                     "true damage -> mesh signed distance (+: mesh above): p10 %.2f median %.2f "
                     "p90 %.2f mm\n",
                     d[d.size() / 10], d[d.size() / 2], d[d.size() * 9 / 10]);
      }
    }
    std::fprintf(stderr,
                 "true damage: steep (>60 deg) %.0f mm2, recall %.1f %%; flat %.0f mm2, recall "
                 "%.1f %%; under holes of the mesh %.0f mm2\n",
                 a_steep, 100 * m_steep / std::max(a_steep, 1e-9), a_flat,
                 100 * m_flat / std::max(a_flat, 1e-9), hole);
    // Roughness: 3D area over top-down area of the damaged faces, truth and measured.
    auto area_ratio = [](const ColoredMesh& m, const std::vector<std::uint8_t>& damaged) {
      double a3 = 0, a2 = 0;
      for (size_t f = 0; f < m.triangles.size(); ++f) {
        if (!damaged[f]) continue;
        const auto& t = m.triangles[f];
        const Eigen::Vector3d n =
            (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
        a3 += 0.5 * n.norm();
        a2 += 0.5 * std::abs(n.z());
      }
      return a2 > 0 ? a3 / a2 : 0.0;
    };
    std::fprintf(stderr, "damaged faces, 3D area / top-down area: truth %.3f, measured %.3f\n",
                 area_ratio(gt, gt_damage), area_ratio(mesh, damage.at("230")));
    // The same for every face over the true damage and over sound slab (by the truth's label at
    // the face's centre, away from the sawcut groove), whatever its colour: how much rougher the
    // reconstruction is there.
    const double groove_clear =
        0.5 * scene.value("scene", nlohmann::json::object()).value("groove_width_mm", 0.0) + 1.0;
    auto region_ratio = [&](const ColoredMesh& m, int label) {
      std::vector<std::uint8_t> in(m.triangles.size(), 0);
      for (size_t f = 0; f < m.triangles.size(); ++f) {
        const auto& t = m.triangles[f];
        const Eigen::Vector3d c = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3;
        in[f] = std::abs(c.y()) > groove_clear && gt_grid.At(c.x(), c.y()) == label;
      }
      return area_ratio(m, in);
    };
    std::fprintf(
        stderr,
        "all faces off the groove, 3D area / top-down area: over true damage truth %.3f, measured "
        "%.3f; over sound surface truth %.3f, measured %.3f\n",
        region_ratio(gt, 1), region_ratio(mesh, 1), region_ratio(gt, 0), region_ratio(mesh, 0));
    // Roughness by scale: the mean area factor sqrt(1 + |grad z|^2) with the gradient taken
    // over baselines of 0.8 to 8 mm, over the true damage off the groove, truth and measured;
    // and the height difference there. Extra area that only the short baselines show is noise
    // finer than the damage's relief.
    {
      const std::vector<float>& gz = gt_z;
      const std::vector<float>& mz = mesh_z;
      std::fprintf(stderr,
                   "true damage off the groove, area factor by baseline (truth / measured):");
      for (int b : {2, 5, 10, 20}) {
        double sg = 0, sm = 0;
        long n = 0;
        for (int j = b; j + b < gt_grid.h; ++j) {
          for (int i = b; i + b < gt_grid.w; ++i) {
            const size_t k = static_cast<size_t>(j) * gt_grid.w + i;
            if (gt_grid.label[k] != 1) continue;
            const double y = gt_grid.y0 + (j + 0.5) * kCellMm;
            if (std::abs(y) <= groove_clear) continue;
            auto at = [&](const std::vector<float>& z, int di, int dj) {
              return z[static_cast<size_t>(j + dj) * gt_grid.w + (i + di)];
            };
            const float g[4] = {at(gz, b, 0), at(gz, -b, 0), at(gz, 0, b), at(gz, 0, -b)};
            const float m[4] = {at(mz, b, 0), at(mz, -b, 0), at(mz, 0, b), at(mz, 0, -b)};
            bool ok = true;
            for (int q = 0; q < 4; ++q) ok = ok && !std::isnan(g[q]) && !std::isnan(m[q]);
            if (!ok) continue;
            const double d = 2 * b * kCellMm;
            sg += std::hypot(1.0, std::hypot((g[0] - g[1]) / d, (g[2] - g[3]) / d));
            sm += std::hypot(1.0, std::hypot((m[0] - m[1]) / d, (m[2] - m[3]) / d));
            ++n;
          }
        }
        std::fprintf(stderr, " %.1f mm %.3f / %.3f;", 2 * b * kCellMm, n ? sg / n : 0,
                     n ? sm / n : 0);
      }
      double se = 0, sa = 0;
      long n = 0;
      for (size_t k = 0; k < gz.size(); ++k) {
        if (gt_grid.label[k] != 1 || std::isnan(gz[k]) || std::isnan(mz[k])) continue;
        se += (mz[k] - gz[k]) * (mz[k] - gz[k]);
        sa += std::abs(mz[k] - gz[k]);
        ++n;
      }
      std::fprintf(stderr, " height error rms %.2f mean abs %.2f mm\n", n ? std::sqrt(se / n) : 0,
                   n ? sa / n : 0);
    }
    // Where the damaged 3D area lies: over the sawcut groove (|y| within its half width plus
    // 1 mm) or on the slab; steep (> 60 deg) or not.
    const double groove_half =
        0.5 * scene.value("scene", nlohmann::json::object()).value("groove_width_mm", 0.0) + 1.0;
    auto area_split = [&](const ColoredMesh& m, const std::vector<std::uint8_t>& damaged) {
      std::array<double, 4> a{};  // groove steep, groove flat, slab steep, slab flat
      for (size_t f = 0; f < m.triangles.size(); ++f) {
        if (!damaged[f]) continue;
        const auto& t = m.triangles[f];
        const Eigen::Vector3d n =
            (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
        const double y =
            (m.positions[t[0]].y() + m.positions[t[1]].y() + m.positions[t[2]].y()) / 3;
        const bool steep = std::abs(n.z()) < 0.5 * n.norm();
        a[(std::abs(y) < groove_half ? 0 : 2) + (steep ? 0 : 1)] += 0.5 * n.norm();
      }
      return a;
    };
    const auto at = area_split(gt, gt_damage), am = area_split(mesh, damage.at("230"));
    std::fprintf(
        stderr,
        "damaged 3D area (mm2) truth / measured: over the groove (|y| < %.1f) steep %.0f / "
        "%.0f, flat %.0f / %.0f; slab steep %.0f / %.0f, flat %.0f / %.0f\n",
        groove_half, at[0], am[0], at[1], am[1], at[2], am[2], at[3], am[3]);
    std::fprintf(stderr,
                 "sawcut groove width: measured %.2f mm (excluded from damage: %s), "
                 "true %.2f mm\n",
                 recon.value("alignment", nlohmann::json::object()).value("groove_width_mm", 0.0),
                 groove_width > 0 ? "yes" : "no", 2 * (groove_half - 1.0));
  }
  if (std::getenv("VALIDATE_VERTEX_VOTES")) {
    // Faces with at least k of their 3 vertices red at t = 230 (the method's rule is k = 3):
    // how much of the recall the all-three rule costs at damage boundaries.
    const std::vector<std::uint8_t>& all3 = damage.at("230");
    for (int k = 1; k <= 3; ++k) {
      std::vector<std::uint8_t> d(mesh.triangles.size(), 0);
      for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        int red = 0;
        for (int c = 0; c < 3; ++c) {
          const auto& col = mesh.colors[mesh.triangles[f][c]];
          red += col.r > 230 && std::max(col.g, col.b) < 255 - 230;
        }
        // Keep the exclusions (markers, groove) of the all-three rule's faces.
        d[f] = red >= k && (k == 3 ? all3[f] : 1);
      }
      const Score sc = score(d);
      std::fprintf(stderr, "%s >= %d of 3 red: recall %.1f %% error %.1f %% JDI %.2f (true %.2f)\n",
                   r.name.c_str(), k, 100 * sc.recall, 100 * sc.error, sc.jdi, r.truth_jdi);
    }
  }
  if (std::getenv("VALIDATE_DIFF_PNG")) {
    // Top-down comparison at t = 230: green both, red missed, blue false, grey surface.
    const LabelGrid pred = Rasterize(mesh, damage.at("230"), lo, hi);
    cv::Mat img(gt_grid.h, gt_grid.w, CV_8UC3, cv::Scalar(255, 255, 255));
    for (int j = 0; j < gt_grid.h; ++j) {
      for (int i = 0; i < gt_grid.w; ++i) {
        const size_t k = static_cast<size_t>(j) * gt_grid.w + i;
        const int g = gt_grid.label[k], q = pred.label[k];
        cv::Vec3b c(255, 255, 255);
        if (g == 1 && q == 1)
          c = {0, 160, 0};
        else if (g == 1)
          c = {0, 0, 255};
        else if (q == 1)
          c = {255, 0, 0};
        else if (q == 0)
          c = {200, 200, 200};
        img.at<cv::Vec3b>(gt_grid.h - 1 - j, i) = c;
      }
    }
    cv::imwrite((report_dir / "validate_diff.png").string(), img);
    {
      // True damage and the share of it missed, by distance from the groove's rim (top-down).
      const double half =
          0.5 * scene.value("scene", nlohmann::json::object()).value("groove_width_mm", 0.0);
      const double edges[] = {0, 1, 2, 3, 5, 10, 20, 1e9};
      double truth[7] = {0}, missed[7] = {0}, missed_red[7] = {0};
      // Faces whose three vertices are red at t = 230, whatever the exclusions: a missed cell
      // that is red there was taken out by an exclusion (the groove, the markers), one that is
      // not was never painted red.
      std::vector<std::uint8_t> all_red(mesh.triangles.size(), 0);
      for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        bool red = true;
        for (const std::uint32_t v : mesh.triangles[f]) {
          red = red && jointdq::IsDamageColor(mesh.colors[v], 230, jointdq::DamageRule::kRed);
        }
        all_red[f] = red;
      }
      const LabelGrid red_anyway = Rasterize(mesh, all_red, lo, hi);
      // The fused damage probability there (with the true masks painted in: the views' share
      // of red votes), for the missed cells 0-3 mm beyond the rim.
      const std::vector<float> share =
          mesh.damage.empty() ? std::vector<float>()
                              : RasterizeVertexValue(mesh, gt_grid, [&](std::uint32_t v) {
                                  return static_cast<double>(mesh.damage[v]);
                                });
      double share_bins[5] = {0, 0, 0, 0, 0};  // < 0.1, 0.1-0.3, 0.3-0.5, >= 0.5, no surface
      std::vector<double> dz_minus, dz_plus;   // measured - true height there, each side
      for (int j = 0; j < gt_grid.h; ++j) {
        const double d = std::abs(gt_grid.y0 + (j + 0.5) * kCellMm) - half;
        int b = 0;
        while (b < 6 && d >= edges[b + 1]) ++b;
        if (d < 0) continue;
        for (int i = 0; i < gt_grid.w; ++i) {
          const size_t k = static_cast<size_t>(j) * gt_grid.w + i;
          if (gt_grid.label[k] != 1) continue;
          truth[b] += kCellMm * kCellMm;
          if (pred.label[k] != 1) missed[b] += kCellMm * kCellMm;
          if (pred.label[k] != 1 && red_anyway.label[k] == 1) missed_red[b] += kCellMm * kCellMm;
          if (pred.label[k] != 1 && red_anyway.label[k] != 1 && d < 3 && !share.empty()) {
            const float p = share[k];
            share_bins[std::isnan(p) ? 4
                       : p < 0.1     ? 0
                       : p < 0.3     ? 1
                       : p < 0.5     ? 2
                                     : 3] += kCellMm * kCellMm;
            if (p < 0.1 && !std::isnan(mesh_z[k]) && !std::isnan(gt_z[k])) {
              const double y = gt_grid.y0 + (j + 0.5) * kCellMm;
              (y > 0 ? dz_plus : dz_minus).push_back(mesh_z[k] - gt_z[k]);
            }
          }
        }
      }
      for (int b = 0; b < 7; ++b) {
        std::fprintf(stderr,
                     "true damage %4.0f-%4.0f mm beyond the groove's rim: %6.0f mm2, %5.1f %% "
                     "missed (%5.1f %% red but not counted)\n",
                     edges[b], std::min(edges[b + 1], 999.0), truth[b],
                     truth[b] > 0 ? 100 * missed[b] / truth[b] : 0.0,
                     truth[b] > 0 ? 100 * missed_red[b] / truth[b] : 0.0);
      }
      if (!share.empty()) {
        std::fprintf(stderr,
                     "missed and not red 0-3 mm beyond the rim, by fused damage probability: "
                     "< 0.1 %.0f, 0.1-0.3 %.0f, 0.3-0.5 %.0f, >= 0.5 %.0f mm2, no surface %.0f "
                     "mm2\n",
                     share_bins[0], share_bins[1], share_bins[2], share_bins[3], share_bins[4]);
        for (auto* dz : {&dz_minus, &dz_plus}) {
          if (dz->empty()) continue;
          std::sort(dz->begin(), dz->end());
          std::fprintf(stderr,
                       "  of those under 0.1 on the %s side: %zu cells, measured - true height "
                       "p10 %.2f median %.2f p90 %.2f mm\n",
                       dz == &dz_minus ? "-y" : "+y", dz->size(), (*dz)[dz->size() / 10],
                       (*dz)[dz->size() / 2], (*dz)[dz->size() * 9 / 10]);
        }
      }
    }
    {
      // Missed true damage (top-down, off the groove band) by the measured height there: what
      // the depression growth (QuantifyOptions::grow_depth_mm) can still reach.
      const std::vector<float>& zm = mesh_z;
      const double cell_area = kCellMm * kCellMm;
      double bins[5] = {0, 0, 0, 0, 0};  // > -1, -1..-2, -2..-3, < -3, hole
      double gt_area = 0;
      const double groove_half =
          0.5 * scene.value("scene", nlohmann::json::object()).value("groove_width_mm", 0.0) + 1.0;
      auto off_groove = [&](int j) {
        return std::abs(gt_grid.y0 + (j + 0.5) * kCellMm) > groove_half;
      };
      for (int j = 0; j < gt_grid.h; ++j) {
        if (!off_groove(j)) continue;
        for (int i = 0; i < gt_grid.w; ++i) {
          const size_t k = static_cast<size_t>(j) * gt_grid.w + i;
          if (gt_grid.label[k] != 1) continue;
          gt_area += cell_area;
          if (pred.label[k] == 1) continue;
          const float z = zm[k];
          bins[std::isnan(z) ? 4 : z > -1 ? 0 : z > -2 ? 1 : z > -3 ? 2 : 3] += cell_area;
        }
      }
      std::fprintf(stderr,
                   "top-down true damage off the groove %.0f mm2; missed at measured z > -1: %.0f, "
                   "-1..-2: %.0f, -2..-3: %.0f, < -3: %.0f, holes %.0f mm2\n",
                   gt_area, bins[0], bins[1], bins[2], bins[3], bins[4]);
    }
    PrintShiftProfile(gt_grid, gt_z, pred, mesh_z);
  }
  return r;
}

}  // namespace

int PaintTruth(const fs::path& synth, const fs::path& report_dir) {
  const nlohmann::json scene = ReadJson(synth / "scene.json");
  int k = 0;
  for (const auto& f : scene["frames"]) {
    const std::string stem = fmt::format("{:04d}", k++);
    const cv::Mat frame = cv::imread((report_dir / "frames" / (stem + ".png")).string());
    const cv::Mat mask =
        cv::imread((synth / f["mask"].get<std::string>()).string(), cv::IMREAD_GRAYSCALE);
    if (frame.empty() || mask.empty()) {
      std::fprintf(stderr, "frame or mask %s missing\n", stem.c_str());
      return 1;
    }
    cv::Mat colored = frame.clone();
    colored.setTo(cv::Scalar(0, 0, 255), mask > 127);
    cv::imwrite((report_dir / "colored" / (stem + ".png")).string(), colored);
    cv::imwrite((report_dir / "probability" / (stem + ".png")).string(), mask);
  }
  const fs::path stages = report_dir / ".jointdq" / "stages.json";
  nlohmann::json st = ReadJson(stages);
  st.erase("reconstruct");
  std::ofstream(stages) << st.dump(1) << "\n";
  std::printf("painted %d frames with the true masks\n", k);
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "paint-truth") == 0) return PaintTruth(argv[2], argv[3]);
  std::vector<std::pair<fs::path, fs::path>> joints;
  fs::path json_out;
  for (int a = 1; a < argc; ++a) {
    if (std::strcmp(argv[a], "--json") == 0 && a + 1 < argc) {
      json_out = argv[++a];
    } else if (a + 1 < argc) {
      joints.emplace_back(argv[a], argv[a + 1]);
      ++a;
    } else {
      std::fprintf(stderr, "usage: validate_eval SYNTH_DIR REPORT_DIR [...] [--json OUT]\n");
      return 2;
    }
  }
  if (joints.empty()) {
    std::fprintf(stderr, "usage: validate_eval SYNTH_DIR REPORT_DIR [...] [--json OUT]\n");
    return 2;
  }
  std::vector<JointResult> results;
  for (const auto& [synth, report] : joints) {
    try {
      results.push_back(Evaluate(synth, report));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "validate_eval: %s\n", e.what());
      return 1;
    }
  }
  const char* rules[] = {"190", "210", "230", "250", "fused"};
  std::printf("\nTable 2: 3D damage against ground truth (label transfer on the slab plane)\n");
  std::printf("%-14s %-9s %9s |", "joint", "surface", "true JDI");
  for (const char* rule : rules) std::printf(" %-22s|", (std::string("t=") + rule).c_str());
  std::printf(" verdict\n%-14s %-9s %9s |", "", "", "%");
  for (size_t i = 0; i < 5; ++i) std::printf(" %6s %6s %7s |", "R %", "E %", "JDI %");
  std::printf("\n");
  std::map<std::string, std::vector<const JointResult*>> by_surface;
  int verdict_agree = 0;
  double max_jdi_diff = 0;
  for (const JointResult& r : results) {
    by_surface[r.surface].push_back(&r);
    std::printf("%-14s %-9s %9.2f |", r.name.c_str(), r.surface.c_str(), r.truth_jdi);
    for (const char* rule : rules) {
      auto it = r.by_rule.find(rule);
      if (it == r.by_rule.end()) {
        std::printf(" %6s %6s %7s |", "-", "-", "-");
      } else {
        std::printf(" %6.1f %6.1f %7.2f |", 100 * it->second.recall, 100 * it->second.error,
                    it->second.jdi);
      }
    }
    const bool agree = r.truth_ok == r.decided_ok;
    verdict_agree += agree;
    max_jdi_diff = std::max(max_jdi_diff, std::abs(r.decided_jdi - r.truth_jdi));
    std::printf(" %s (report JDI %.2f)\n", agree ? "agrees" : "DISAGREES", r.decided_jdi);
  }
  std::printf("%-14s %-9s %9s |", "mean", "", "");
  for (const char* rule : rules) {
    double R = 0, E = 0, d = 0;
    int n = 0;
    for (const JointResult& r : results) {
      auto it = r.by_rule.find(rule);
      if (it == r.by_rule.end()) continue;
      R += it->second.recall;
      E += it->second.error;
      d += std::abs(it->second.jdi - r.truth_jdi);
      ++n;
    }
    if (n == 0) {
      std::printf(" %6s %6s %7s |", "-", "-", "-");
    } else {
      std::printf(" %6.1f %6.1f %7.2f |", 100 * R / n, 100 * E / n, d / n);
    }
  }
  std::printf(" (last column: mean |JDI - true JDI|)\n");
  // Pooled: every joint's damage counts by its area (a 94 mm2 joint weighs what its area does).
  std::printf("%-14s %-9s %9s |", "pooled", "", "");
  for (const char* rule : rules) {
    double matched = 0, false_area = 0, truth = 0;
    for (const JointResult& r : results) {
      auto it = r.by_rule.find(rule);
      if (it == r.by_rule.end()) continue;
      matched += it->second.recall * it->second.truth;
      false_area += it->second.error * it->second.truth;
      truth += it->second.truth;
    }
    if (truth > 0) {
      std::printf(" %6.1f %6.1f %7s |", 100 * matched / truth, 100 * false_area / truth, "");
    } else {
      std::printf(" %6s %6s %7s |", "-", "-", "-");
    }
  }
  std::printf(" (over all the joints' true damaged area)\n");
  std::printf("\nper surface at t=230 and fused (mean over joints)\n");
  std::printf("%-9s %3s | %7s %7s %9s | %7s %7s %9s\n", "surface", "n", "R230 %", "E230 %",
              "|dJDI|230", "Rfused", "Efused", "|dJDI|f");
  for (const auto& [surface, list] : by_surface) {
    double v[6] = {0, 0, 0, 0, 0, 0};
    for (const JointResult* r : list) {
      const Score& a = r->by_rule.at("230");
      v[0] += a.recall;
      v[1] += a.error;
      v[2] += std::abs(a.jdi - r->truth_jdi);
      if (r->by_rule.count("fused")) {
        const Score& b = r->by_rule.at("fused");
        v[3] += b.recall;
        v[4] += b.error;
        v[5] += std::abs(b.jdi - r->truth_jdi);
      }
    }
    const double n = static_cast<double>(list.size());
    std::printf("%-9s %3zu | %7.1f %7.1f %9.2f | %7.1f %7.1f %9.2f\n", surface.c_str(), list.size(),
                100 * v[0] / n, 100 * v[1] / n, v[2] / n, 100 * v[3] / n, 100 * v[4] / n, v[5] / n);
  }
  std::printf(
      "\naccept/reject agrees with the truth on %d of %zu joints; largest |JDI - true JDI| "
      "of the deciding JDI: %.2f points\n",
      verdict_agree, results.size(), max_jdi_diff);

  std::printf("\nTable 3: time per stage (s)\n%-14s %7s %7s %8s %12s %9s %7s %8s %6s\n", "joint",
              "frames", "frames", "segment", "reconstruct", "quantify", "report", "total", "reg.");
  std::map<std::string, double> mean;
  for (const JointResult& r : results) {
    auto t = [&](const char* k) { return r.timings.count(k) ? r.timings.at(k) : 0.0; };
    std::printf("%-14s %7d %7.1f %8.1f %12.1f %9.1f %7.1f %8.1f %3d/%d\n", r.name.c_str(), r.frames,
                t("frames"), t("segment"), t("reconstruct"), t("quantify"), t("report"), t("total"),
                r.registered, r.frames);
    for (const auto& [k, v] : r.timings) mean[k] += v / results.size();
  }
  auto m = [&](const char* k) { return mean.count(k) ? mean.at(k) : 0.0; };
  std::printf("%-14s %7s %7.1f %8.1f %12.1f %9.1f %7.1f %8.1f\n", "mean", "", m("frames"),
              m("segment"), m("reconstruct"), m("quantify"), m("report"), m("total"));

  if (!json_out.empty()) {
    nlohmann::json j = nlohmann::json::array();
    for (const JointResult& r : results) {
      nlohmann::json rules_json;
      for (const auto& [k, sc] : r.by_rule) {
        rules_json[k] = {{"recall", sc.recall},
                         {"error", sc.error},
                         {"jdi_percent", sc.jdi},
                         {"damage_area_mm2", sc.area}};
      }
      j.push_back({{"joint", r.name},
                   {"surface", r.surface},
                   {"truth_jdi_percent", r.truth_jdi},
                   {"truth_damage_area_mm2", r.truth_area},
                   {"report_jdi_percent", r.decided_jdi},
                   {"verdict_agrees", r.truth_ok == r.decided_ok},
                   {"rules", rules_json},
                   {"timings_s", r.timings}});
    }
    std::ofstream(json_out) << j.dump(2) << "\n";
  }
  return 0;
}
