// validate_eval: the paper's Tables 2 and 3 for `jointdq run` against synthetic ground truth.
//
//   validate_eval SYNTH_DIR REPORT_DIR [SYNTH_DIR REPORT_DIR ...] [--json OUT.json] [flags]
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
// Flags (any order, among the pairs; `validate_eval --help` lists them):
//   --diagnostics adds per joint REPORT_DIR/validate_diff.png (top-down, green found, red
//     missed, blue false), recall of steep and flat true damage, the true damage's signed
//     distance to the mesh, 3D / top-down area of the damaged faces, where the damaged 3D area
//     lies (over the sawcut groove or on the slab, steep or flat; truth and measured), the
//     roughness of the true damage by scale (area factor over 0.8 to 8 mm baselines) with the
//     height error there, the true damage missed by distance from the groove's rim and by the
//     measured height there, the label IoU and relief |dz| for shifts along the joint, and the
//     measured damage outside the truth's extent (the synthetic joints have damage only inside
//     it).
//   --prob-sweep scores the fused probability at minimum probabilities 0.2-0.8, --hysteresis the
//     red faces at t = 230 grown over the connected faces that the fused probability marks at
//     0.2-0.5, --vertex-votes the faces with at least 1, 2 or 3 vertices red at t = 230,
//     --iso-split the area inside the iso-line of the interpolated fused probability at
//     0.3-0.7 (the faces it crosses split 16-fold, nothing asked of the views again),
//     --oracle the mesh's faces labelled by the truth (under the centroid, or under all three
//     vertices): the recall and JDI no decision on that mesh can pass.
//   --groove-profile prints the sawcut groove's cross-section in the truth's frame.
//   --groove-width-mm, --groove-rim-mm, --groove-max-height-mm (with a 1 mm margin unless
//     --groove-height-margin-mm), --grow-depth-mm and --grow-groove-margin-mm (as in `jointdq
//     quantify`) override the report's own groove exclusion and depression growth.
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

#include "core/camera_json.h"
#include "io/ply_reader.h"
#include "metrics/surface_distance.h"
#include "quantify/quantify.h"
#include "reconstruct/geometry.h"
#include "reconstruct/plan_fusion.h"
#include "reconstruct/reconstruct.h"

namespace fs = std::filesystem;
using jointdq::ColoredMesh;
using namespace jointdq;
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
  // The damage seen from above (mm2): the truth's, and the report's beside its 3D area (the
  // report's mesh quantified with the report's settings, in its own frame and mm).
  double truth_planimetric = 0, report_area = 0, report_planimetric = 0;
  // The same with the faces decided the other way (by their vertices where the report decided
  // on the plan, and on the plan where it decided by the vertices).
  double other_area = 0, other_planimetric = 0;
  std::string decided_on = "vertices";
  std::map<std::string, Score> by_rule;  // "190".."250", "fused"
  bool truth_ok = true, decided_ok = true;
  double decided_jdi = 0;
  std::map<std::string, double> timings;
  double peak_memory_mb = 0;  // of the last `jointdq run` into the report; 0: not recorded
  int frames = 0, registered = 0;
};

// What the flags change (see the header comment); the defaults give the plain tables.
struct EvalOptions {
  // Overrides of the report's own quantify settings (unset: the report's).
  std::optional<double> groove_width_mm;
  std::optional<double> groove_rim_mm;
  std::optional<double> groove_margin_mm;
  std::optional<double> plan_cell_mm;
  std::optional<double> groove_max_height_mm;  // also sets the height margin to 1 mm
  std::optional<double> groove_height_margin_mm;
  std::optional<double> grow_depth_mm;
  std::optional<double> grow_groove_margin_mm;
  bool prob_sweep = false;
  bool hysteresis = false;
  bool groove_profile = false;
  bool vertex_votes = false;
  bool plan_votes = false;
  bool iso_split = false;
  bool oracle = false;
  bool diagnostics = false;
  // The tables' thresholds decided by the faces' three vertices or on the plan, whichever the
  // report decided by unless one of these says.
  bool vertices = false;
  bool plan = false;
};

using FaceSet = std::vector<std::uint8_t>;  // per face, 1 = damaged

// One joint's files: the truth (SYNTH_DIR) and what `jointdq run` wrote (REPORT_DIR).
struct JointFiles {
  nlohmann::json scene, report, cams, recon;
  ColoredMesh gt;
  FaceSet gt_damage;              // the true damage: gt_mesh.ply's pure red faces
  double gt_planimetric_mm2 = 0;  // their area seen from above
  ColoredMesh mesh;               // the report's, in its slab frame until AlignToTruth
};

JointFiles ReadJointFiles(const fs::path& synth, const fs::path& report_dir) {
  JointFiles f;
  f.scene = ReadJson(synth / "scene.json");
  f.report = ReadJson(report_dir / "report.json");
  f.cams = ReadJson(report_dir / "reconstruction" / "cameras.json");
  f.gt = jointdq::ReadPly(synth / "gt_mesh.ply");
  const jointdq::quantify::QuantifyResult truth =
      jointdq::quantify::Quantify(f.gt, jointdq::quantify::QuantifyOptions());
  f.gt_damage = truth.face_is_damage;
  f.gt_planimetric_mm2 = truth.damage_planimetric_area_mm2;
  f.mesh = jointdq::ReadPly(report_dir / "reconstruction" / "mesh.ply");
  f.recon = ReadJson(report_dir / "reconstruction" / "recon.json");
  return f;
}

// The truth and the report's verdict, timings and frame counts.
JointResult ReportFacts(const std::string& name, const JointFiles& f) {
  JointResult r;
  r.name = name;
  r.surface = f.scene.value("surface", "?");
  r.truth_area = f.scene["ground_truth"]["damage_area_mm2"].get<double>();
  r.truth_jdi = f.scene["ground_truth"]["jdi_percent"].get<double>();
  r.truth_planimetric = f.gt_planimetric_mm2;
  r.truth_ok = r.truth_jdi < f.report["accept_below_percent"].get<double>();
  r.decided_ok = f.report["acceptable"].get<bool>();
  r.decided_jdi = f.report["jdi_percent"].get<double>();
  for (const auto& [k, v] : f.report["timings_s"].items()) r.timings[k] = v.get<double>();
  r.peak_memory_mb = f.report.value("run_peak_memory_mb", 0.0);
  r.frames = f.report["frames_used"].get<int>();
  r.registered = f.report["frames_registered"].get<int>();
  return r;
}

// The quantify settings the report was measured with, in the report's frame (before the
// alignment), with the flags' overrides: its marker exclusion, window along the joint
// (report.json "window"; older reports: none), sawcut groove and depression growth.
jointdq::quantify::QuantifyOptions ReportQuantifyOptions(const JointFiles& f,
                                                         const EvalOptions& eo) {
  jointdq::quantify::QuantifyOptions o;
  const double exclusion = f.report["markers_excluded"].value("scale", 1.4);
  for (const auto& m : f.recon["markers"]) {
    std::array<Eigen::Vector2d, 4> q;
    for (int c = 0; c < 4; ++c) {
      q[c] = Eigen::Vector2d(m["corners_world"][c][0].get<double>(),
                             m["corners_world"][c][1].get<double>());
    }
    o.excluded_quads.push_back(jointdq::quantify::ScaleQuad(q, exclusion));
  }
  if (f.report.contains("window") && f.report["window"]["x_from_mm"].is_number()) {
    o.window_x_from = f.report["window"]["x_from_mm"].get<double>();
    o.window_x_to = f.report["window"]["x_to_mm"].get<double>();
  }
  const nlohmann::json groove = f.report.value("groove_excluded", nlohmann::json::object());
  o.groove_width_mm = eo.groove_width_mm.value_or(groove.value("width_mm", 0.0));
  // Reports from before the groove's rim rule (no "rim_mm"): a rim as wide as the groove's
  // half width reproduces them.
  o.groove_rim_mm = eo.groove_rim_mm.value_or(groove.value("rim_mm", 0.5 * o.groove_width_mm));
  o.groove_margin_mm = eo.groove_margin_mm.value_or(groove.value("margin_mm", 0.0));
  // Reports from before the rule for surfaces above the slab at the groove: none.
  o.groove_max_height_mm = groove.value("max_height_mm", 0.0);
  o.groove_height_margin_mm = groove.value("height_margin_mm", 0.0);
  if (eo.groove_max_height_mm) {
    o.groove_max_height_mm = *eo.groove_max_height_mm;
    o.groove_height_margin_mm = 1.0;
  }
  if (eo.groove_height_margin_mm) o.groove_height_margin_mm = *eo.groove_height_margin_mm;
  // The depression growth (depth 0: off) needs the groove to keep it off the joint.
  const nlohmann::json growth = f.report.value("depression_growth", nlohmann::json::object());
  const double grow_depth = eo.grow_depth_mm.value_or(growth.value("depth_mm", 0.0));
  o.grow_depth_mm = o.groove_width_mm > 0 ? grow_depth : 0.0;
  o.grow_groove_margin_mm =
      eo.grow_groove_margin_mm.value_or(growth.value("groove_margin_mm", o.grow_groove_margin_mm));
  return o;
}

FaceSet DamagedFaces(const ColoredMesh& mesh, const jointdq::quantify::QuantifyOptions& o) {
  return jointdq::quantify::Quantify(mesh, o).face_is_damage;
}

jointdq::quantify::QuantifyOptions ByProbability(jointdq::quantify::QuantifyOptions o,
                                                 double min_probability) {
  o.rule = jointdq::quantify::DamageRule::kProbability;
  o.min_probability = min_probability;
  return o;
}

// The tables' rules: red at each of kThresholds ("190".."250") and the fused probability at
// the default minimum ("fused"; when the mesh has one), decided as `base` decides (on its plan
// when it has one), and red at 230 decided by the three vertices ("vert") and on the plan
// ("plan").
std::map<std::string, FaceSet> DamageByRule(const ColoredMesh& mesh,
                                            const jointdq::quantify::QuantifyOptions& base,
                                            const jointdq::quantify::QuantifyOptions& by_vertices,
                                            const jointdq::quantify::QuantifyOptions& by_plan) {
  std::map<std::string, FaceSet> damage;
  for (int t : kThresholds) {
    jointdq::quantify::QuantifyOptions o = base;
    o.threshold = t;
    damage[std::to_string(t)] = DamagedFaces(mesh, o);
  }
  if (!mesh.damage.empty() && (!base.plan || !base.plan->damage.empty())) {
    damage["fused"] = DamagedFaces(mesh, ByProbability(base, base.min_probability));
  }
  for (auto [key, o] : {std::pair{"vert", by_vertices}, std::pair{"plan", by_plan}}) {
    o.threshold = 230;
    damage[key] = DamagedFaces(mesh, o);
  }
  return damage;
}

// A damage set scored after the tables' rules (--prob-sweep, --hysteresis).
struct Variant {
  const char* label;  // printed before the minimum probability
  double min_probability;
  FaceSet damaged;
};

// The fused probability's threshold: recall / error / JDI at several minimum probabilities.
std::vector<Variant> ProbabilitySweep(const ColoredMesh& mesh,
                                      const jointdq::quantify::QuantifyOptions& base) {
  std::vector<Variant> out;
  for (double p : {0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8}) {
    out.push_back({"p>=", p, DamagedFaces(mesh, ByProbability(base, p))});
  }
  return out;
}

// For each face, the faces it shares an edge with.
std::vector<std::vector<int>> EdgeNeighbours(const ColoredMesh& mesh) {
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
  return neighbours;
}

// Hysteresis in 3D: the red faces at t = 230, grown over the edge-connected faces that the
// fused probability marks at a lower minimum (exclusions kept).
std::vector<Variant> Hysteresis(const ColoredMesh& mesh,
                                const jointdq::quantify::QuantifyOptions& base,
                                const FaceSet& red230) {
  const std::vector<std::vector<int>> neighbours = EdgeNeighbours(mesh);
  std::vector<Variant> out;
  for (double p : {0.2, 0.3, 0.4, 0.5}) {
    const FaceSet low = DamagedFaces(mesh, ByProbability(base, p));
    FaceSet grown = red230;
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
    out.push_back({"red 230 grown over p>=", p, std::move(grown)});
  }
  return out;
}

// Geometric refinement (ICP, rigid, on the surfaces only): a 0.05 deg error of the camera fit
// tilts the slab by 0.4 mm at the cameras' height, which the damage labels would otherwise
// count as misplaced damage. Pairs only vertices 5 mm inside the truth's extent [lo, hi].
void RefineByIcp(const ColoredMesh& gt, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                 ColoredMesh& mesh) {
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

// The truth and the report's mesh in the truth's frame, on the truth's 0.2 mm grid.
struct Comparison {
  Comparison(const ColoredMesh& truth, const FaceSet& truth_damage, const ColoredMesh& aligned,
             const Eigen::Vector2d& extent_lo, const Eigen::Vector2d& extent_hi,
             double true_groove_half)
      : gt(truth),
        gt_damage(truth_damage),
        mesh(aligned),
        lo(extent_lo),
        hi(extent_hi),
        gt_grid(Rasterize(truth, truth_damage, extent_lo, extent_hi)),
        groove_half(true_groove_half) {}

  const ColoredMesh& gt;
  const FaceSet& gt_damage;
  const ColoredMesh& mesh;
  Eigen::Vector2d lo, hi;  // the truth's extent on the slab plane
  LabelGrid gt_grid;
  std::vector<float> gt_z, mesh_z;  // surface heights on gt_grid (only for --diagnostics)
  double groove_half;               // half the true sawcut groove's width, mm
};

// Brings the report's mesh into the truth's frame: by the markers when two of them match, else
// by the cameras, then refined by ICP.
void AlignToTruth(JointFiles& f, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const Similarity3 s_cams = AlignReportToTruth(f.cams, f.scene);
  const std::optional<Similarity3> s_markers = AlignMarkersToTruth(f.recon, f.scene);
  const Similarity3 s = s_markers ? *s_markers : s_cams;
  for (auto& p : f.mesh.positions) p = s.Apply(p);
  RefineByIcp(f.gt, lo, hi, f.mesh);
}

// Recall and error of a damage set of the aligned mesh against the truth.
Score ScoreOf(const Comparison& c, const FaceSet& damaged) {
  Score sc;
  const LabelGrid grid = Rasterize(c.mesh, damaged, c.lo, c.hi);
  double gt_total = 0, pred_total = 0;
  const double gt_matched = MatchedArea(c.gt, c.gt_damage, grid, &gt_total);
  const double pred_matched = MatchedArea(c.mesh, damaged, c.gt_grid, &pred_total);
  // Areas in the truth's mm (the similarity's scale is ~1; pred area uses aligned positions).
  sc.recall = gt_total > 0 ? gt_matched / gt_total : 1;
  sc.error = gt_total > 0 ? (pred_total - pred_matched) / gt_total : 0;
  sc.area = pred_total;
  sc.truth = gt_total;
  sc.jdi = jointdq::quantify::JdiPercent(pred_total, 500, 25);
  return sc;
}

void PrintVariants(const Comparison& c, const JointResult& r,
                   const std::vector<Variant>& variants) {
  for (const Variant& v : variants) {
    const Score sc = ScoreOf(c, v.damaged);
    std::fprintf(stderr, "%s %s%.1f: recall %.1f %% error %.1f %% JDI %.2f (true %.2f)\n",
                 r.name.c_str(), v.label, v.min_probability, 100 * sc.recall, 100 * sc.error,
                 sc.jdi, r.truth_jdi);
  }
}

// The sawcut groove's cross-section in the truth's frame: per 0.25 mm across the joint, the
// share of each mesh's vertices more than 1.5 mm below the slab (DetectJointLine's rim at
// depth 3 mm) and their median height, and where the report put y = 0 (report_y: each
// vertex's y in the report's frame).
void PrintGrooveProfile(const Comparison& c, const std::vector<double>& report_y) {
  constexpr double kBin = 0.25, kReach = 10;
  const int bins = static_cast<int>(2 * kReach / kBin);
  std::vector<double> median_gt, median_mesh;
  auto profile = [&](const jointdq::ColoredMesh& m, std::vector<double>& median) {
    std::vector<double> in(static_cast<size_t>(bins), 0), all(in.size(), 0);
    std::vector<std::vector<double>> z(in.size());
    for (const auto& p : m.positions) {
      if (p.x() < c.lo.x() + 5 || p.x() > c.hi.x() - 5) continue;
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
  const std::vector<double> p_gt = profile(c.gt, median_gt), p_mesh = profile(c.mesh, median_mesh);
  double y0 = 0;
  int n0 = 0;
  for (size_t v = 0; v < c.mesh.positions.size(); ++v) {
    if (std::abs(report_y[v]) < 0.05) {
      y0 += c.mesh.positions[v].y();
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

Eigen::Vector3d FaceCentre(const ColoredMesh& m, const jointdq::Triangle& t) {
  return (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3;
}

// Twice the face's area, along its normal.
Eigen::Vector3d FaceNormal(const ColoredMesh& m, const jointdq::Triangle& t) {
  return (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
}

// The synthetic joints have damage only inside the truth's extent.
void PrintDamageOutsideExtent(const Comparison& c, const FaceSet& red230) {
  double outside = 0;
  for (size_t f = 0; f < c.mesh.triangles.size(); ++f) {
    if (!red230[f]) continue;
    const auto& t = c.mesh.triangles[f];
    const Eigen::Vector3d p = FaceCentre(c.mesh, t);
    if (p.x() < c.lo.x() || p.x() > c.hi.x() || p.y() < c.lo.y() || p.y() > c.hi.y()) {
      outside += jointdq::TriangleArea(c.mesh, t);
    }
  }
  std::fprintf(stderr, "measured damage outside the truth's extent: %.0f mm2\n", outside);
}

// Recall by steepness of the true damaged faces, the true damage under holes of the mesh, and
// the true damage's signed distance to the mesh. `pred`: the red faces at t = 230.
void PrintTrueDamageBySteepness(const Comparison& c, const LabelGrid& pred) {
  double a_steep = 0, m_steep = 0, a_flat = 0, m_flat = 0, hole = 0;
  for (size_t f = 0; f < c.gt.triangles.size(); ++f) {
    if (!c.gt_damage[f]) continue;
    const auto& t = c.gt.triangles[f];
    const Eigen::Vector3d n = FaceNormal(c.gt, t);
    const double area = 0.5 * n.norm();
    const Eigen::Vector3d p = FaceCentre(c.gt, t);
    const int q = pred.At(p.x(), p.y());
    const bool steep = std::abs(n.z()) < 0.5 * n.norm();
    (steep ? a_steep : a_flat) += area;
    if (q == 1) (steep ? m_steep : m_flat) += area;
    if (q == 255) hole += area;
  }
  const jointdq::MeshDistance to_pred(c.mesh, 10.0);
  std::vector<double> d;
  for (size_t f = 0; f < c.gt.triangles.size(); f += 1) {
    if (!c.gt_damage[f]) continue;
    const Eigen::Vector3d p = FaceCentre(c.gt, c.gt.triangles[f]);
    const Eigen::Vector3d q = to_pred.ClosestPoint(p);
    d.push_back((q - p).norm() * ((q - p).z() >= 0 ? 1 : -1));
  }
  std::sort(d.begin(), d.end());
  if (!d.empty()) {
    std::fprintf(stderr,
                 "true damage -> mesh signed distance (+: mesh above): p10 %.2f median %.2f "
                 "p90 %.2f mm\n",
                 d[d.size() / 10], d[d.size() / 2], d[d.size() * 9 / 10]);
  }
  std::fprintf(stderr,
               "true damage: steep (>60 deg) %.0f mm2, recall %.1f %%; flat %.0f mm2, recall "
               "%.1f %%; under holes of the mesh %.0f mm2\n",
               a_steep, 100 * m_steep / std::max(a_steep, 1e-9), a_flat,
               100 * m_flat / std::max(a_flat, 1e-9), hole);
}

// 3D area over top-down area of the faces in `faces`.
double AreaRatio(const ColoredMesh& m, const FaceSet& faces) {
  double a3 = 0, a2 = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    if (!faces[f]) continue;
    const Eigen::Vector3d n = FaceNormal(m, m.triangles[f]);
    a3 += 0.5 * n.norm();
    a2 += 0.5 * std::abs(n.z());
  }
  return a2 > 0 ? a3 / a2 : 0.0;
}

// Roughness by scale: the mean area factor sqrt(1 + |grad z|^2) with the gradient taken over
// baselines of 0.8 to 8 mm, over the true damage off the groove, truth and measured; and the
// height difference there. Extra area that only the short baselines show is noise finer than
// the damage's relief.
void PrintRoughnessByScale(const Comparison& c, double groove_clear) {
  const LabelGrid& grid = c.gt_grid;
  const std::vector<float>& gz = c.gt_z;
  const std::vector<float>& mz = c.mesh_z;
  std::fprintf(stderr, "true damage off the groove, area factor by baseline (truth / measured):");
  for (int b : {2, 5, 10, 20}) {
    double sg = 0, sm = 0;
    long n = 0;
    for (int j = b; j + b < grid.h; ++j) {
      for (int i = b; i + b < grid.w; ++i) {
        const size_t k = static_cast<size_t>(j) * grid.w + i;
        if (grid.label[k] != 1) continue;
        const double y = grid.y0 + (j + 0.5) * kCellMm;
        if (std::abs(y) <= groove_clear) continue;
        auto at = [&](const std::vector<float>& z, int di, int dj) {
          return z[static_cast<size_t>(j + dj) * grid.w + (i + di)];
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
    std::fprintf(stderr, " %.1f mm %.3f / %.3f;", 2 * b * kCellMm, n ? sg / n : 0, n ? sm / n : 0);
  }
  double se = 0, sa = 0;
  long n = 0;
  for (size_t k = 0; k < gz.size(); ++k) {
    if (grid.label[k] != 1 || std::isnan(gz[k]) || std::isnan(mz[k])) continue;
    se += (mz[k] - gz[k]) * (mz[k] - gz[k]);
    sa += std::abs(mz[k] - gz[k]);
    ++n;
  }
  std::fprintf(stderr, " height error rms %.2f mean abs %.2f mm\n", n ? std::sqrt(se / n) : 0,
               n ? sa / n : 0);
}

// How much rougher the reconstruction is than the truth: 3D / top-down area of the damaged
// faces, then of every face over the true damage and over sound slab (by the truth's label at
// the face's centre, away from the sawcut groove) whatever its colour, then by scale.
void PrintRoughness(const Comparison& c, const FaceSet& red230) {
  std::fprintf(stderr, "damaged faces, 3D area / top-down area: truth %.3f, measured %.3f\n",
               AreaRatio(c.gt, c.gt_damage), AreaRatio(c.mesh, red230));
  const double groove_clear = c.groove_half + 1.0;
  auto region_ratio = [&](const ColoredMesh& m, int label) {
    FaceSet in(m.triangles.size(), 0);
    for (size_t f = 0; f < m.triangles.size(); ++f) {
      const Eigen::Vector3d p = FaceCentre(m, m.triangles[f]);
      in[f] = std::abs(p.y()) > groove_clear && c.gt_grid.At(p.x(), p.y()) == label;
    }
    return AreaRatio(m, in);
  };
  std::fprintf(
      stderr,
      "all faces off the groove, 3D area / top-down area: over true damage truth %.3f, measured "
      "%.3f; over sound surface truth %.3f, measured %.3f\n",
      region_ratio(c.gt, 1), region_ratio(c.mesh, 1), region_ratio(c.gt, 0),
      region_ratio(c.mesh, 0));
  PrintRoughnessByScale(c, groove_clear);
}

// Where the damaged 3D area lies: over the sawcut groove (|y| within its half width plus 1 mm)
// or on the slab; steep (> 60 deg) or not. Then the groove the report measured and excluded.
void PrintAreaSplit(const Comparison& c, const FaceSet& red230, const JointFiles& f,
                    double groove_width) {
  const double groove_half = c.groove_half + 1.0;
  auto area_split = [&](const ColoredMesh& m, const FaceSet& damaged) {
    std::array<double, 4> a{};  // groove steep, groove flat, slab steep, slab flat
    for (size_t k = 0; k < m.triangles.size(); ++k) {
      if (!damaged[k]) continue;
      const auto& t = m.triangles[k];
      const Eigen::Vector3d n = FaceNormal(m, t);
      const double y = (m.positions[t[0]].y() + m.positions[t[1]].y() + m.positions[t[2]].y()) / 3;
      const bool steep = std::abs(n.z()) < 0.5 * n.norm();
      a[(std::abs(y) < groove_half ? 0 : 2) + (steep ? 0 : 1)] += 0.5 * n.norm();
    }
    return a;
  };
  const auto at = area_split(c.gt, c.gt_damage), am = area_split(c.mesh, red230);
  std::fprintf(stderr,
               "damaged 3D area (mm2) truth / measured: over the groove (|y| < %.1f) steep %.0f / "
               "%.0f, flat %.0f / %.0f; slab steep %.0f / %.0f, flat %.0f / %.0f\n",
               groove_half, at[0], am[0], at[1], am[1], at[2], am[2], at[3], am[3]);
  std::fprintf(stderr,
               "sawcut groove width: measured %.2f mm (excluded from damage: %s), "
               "true %.2f mm\n",
               f.recon.value("alignment", nlohmann::json::object()).value("groove_width_mm", 0.0),
               groove_width > 0 ? "yes" : "no", 2 * (groove_half - 1.0));
}

// Each face whose fused damage probability straddles 0.3-0.7 split into kIsoSplit^2 faces, the
// new vertices' positions, colours and probabilities interpolated linearly (no view is asked
// again): the fused-probability rule on the split mesh scores the area inside the iso-line of
// the interpolated probability, not whole faces. recipe[v]: the original vertices and weights
// of split vertex v, so the split mesh follows the original through the alignment.
constexpr int kIsoSplit = 4;
struct SplitVertex {
  std::array<std::uint32_t, 3> v;
  std::array<float, 3> w;
};
ColoredMesh SplitStraddling(const ColoredMesh& mesh, std::vector<SplitVertex>* recipe) {
  ColoredMesh out;
  recipe->clear();
  const auto add = [&](const SplitVertex& s) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    double r = 0, g = 0, b = 0, d = 0;
    for (int i = 0; i < 3; ++i) {
      p += s.w[i] * mesh.positions[s.v[i]];
      r += s.w[i] * mesh.colors[s.v[i]].r;
      g += s.w[i] * mesh.colors[s.v[i]].g;
      b += s.w[i] * mesh.colors[s.v[i]].b;
      d += s.w[i] * mesh.damage[s.v[i]];
    }
    out.positions.push_back(p);
    out.colors.push_back({static_cast<std::uint8_t>(std::lround(r)),
                          static_cast<std::uint8_t>(std::lround(g)),
                          static_cast<std::uint8_t>(std::lround(b))});
    out.damage.push_back(static_cast<float>(d));
    recipe->push_back(s);
    return static_cast<std::uint32_t>(out.positions.size() - 1);
  };
  for (std::uint32_t v = 0; v < mesh.positions.size(); ++v) add({{v, v, v}, {1, 0, 0}});
  std::map<std::array<std::uint32_t, 3>, std::uint32_t> on_edge;  // (a < b, step from a)
  const int k = kIsoSplit;
  for (const auto& t : mesh.triangles) {
    float lo = 1, hi = 0;
    for (const std::uint32_t v : t)
      lo = std::min(lo, mesh.damage[v]), hi = std::max(hi, mesh.damage[v]);
    if (!(lo < 0.7f && hi >= 0.3f)) {
      out.triangles.push_back(t);
      continue;
    }
    std::vector<std::uint32_t> grid((k + 1) * (k + 2) / 2);
    const auto at = [&](int i, int j) -> std::uint32_t& {  // i along t0->t1, j along t0->t2
      return grid[static_cast<size_t>(j * (k + 1) - j * (j - 1) / 2 + i)];
    };
    for (int j = 0; j <= k; ++j) {
      for (int i = 0; i + j <= k; ++i) {
        const int l = k - i - j;
        const float w1 = static_cast<float>(i) / k, w2 = static_cast<float>(j) / k,
                    w0 = static_cast<float>(l) / k;
        if (i == 0 && j == 0) {
          at(i, j) = t[0];
          continue;
        }
        if (i == k) {
          at(i, j) = t[1];
          continue;
        }
        if (j == k) {
          at(i, j) = t[2];
          continue;
        }
        // On an edge: shared with the face on its other side.
        std::uint32_t a = 0, b = 0;
        int step = -1;
        if (j == 0)
          a = t[0], b = t[1], step = i;
        else if (i == 0)
          a = t[0], b = t[2], step = j;
        else if (l == 0)
          a = t[1], b = t[2], step = j;
        if (step >= 0) {
          if (a > b) std::swap(a, b), step = k - step;
          const std::array<std::uint32_t, 3> key{a, b, static_cast<std::uint32_t>(step)};
          const auto it = on_edge.find(key);
          if (it != on_edge.end()) {
            at(i, j) = it->second;
            continue;
          }
          const float s = static_cast<float>(step) / k;
          at(i, j) = on_edge[key] = add({{a, b, b}, {1 - s, s, 0}});
          continue;
        }
        at(i, j) = add({{t[0], t[1], t[2]}, {w0, w1, w2}});
      }
    }
    for (int j = 0; j < k; ++j) {
      for (int i = 0; i + j < k; ++i) {
        out.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
        if (i + j + 1 < k) out.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
      }
    }
  }
  return out;
}

// How many of face f's three vertices are red at t = 230 (the red rule).
int RedVertices(const ColoredMesh& mesh, size_t f) {
  int red = 0;
  for (int v = 0; v < 3; ++v) {
    red += jointdq::quantify::IsDamageColor(mesh.colors[mesh.triangles[f][v]], 230,
                                            jointdq::quantify::DamageRule::kRed);
  }
  return red;
}

// Faces with at least k of their 3 vertices red at t = 230 (the method's rule is k = 3): how
// much of the recall the all-three rule costs at damage boundaries.
void PrintVertexVotes(const Comparison& c, const JointResult& r, const FaceSet& red230) {
  const ColoredMesh& mesh = c.mesh;
  for (int k = 1; k <= 3; ++k) {
    FaceSet d(mesh.triangles.size(), 0);
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      // Keep the exclusions (markers, groove) of the all-three rule's faces.
      d[f] = RedVertices(mesh, f) >= k && (k == 3 ? red230[f] : 1);
    }
    const Score sc = ScoreOf(c, d);
    std::fprintf(stderr, "%s >= %d of 3 red: recall %.1f %% error %.1f %% JDI %.2f (true %.2f)\n",
                 r.name.c_str(), k, 100 * sc.recall, 100 * sc.error, sc.jdi, r.truth_jdi);
  }
}

// The plan's faces at t = 230 that also have at least 1 or 2 of their three vertices red: the
// plan and the surface's own colours agreeing.
void PrintPlanVotes(const Comparison& c, const JointResult& r, const FaceSet& plan230) {
  const ColoredMesh& mesh = c.mesh;
  for (int k = 1; k <= 2; ++k) {
    FaceSet d(mesh.triangles.size(), 0);
    for (size_t f = 0; f < mesh.triangles.size(); ++f)
      d[f] = plan230[f] && RedVertices(mesh, f) >= k;
    const Score sc = ScoreOf(c, d);
    std::fprintf(stderr,
                 "%s plan and >= %d of 3 red: recall %.1f %% error %.1f %% JDI %.2f (true %.2f)\n",
                 r.name.c_str(), k, 100 * sc.recall, 100 * sc.error, sc.jdi, r.truth_jdi);
  }
}

// The ceiling of any face decision on this mesh: faces labelled by the truth itself.
//   "true faces": a face is damage when the truth is damaged under its centroid (no error by
//     construction); its recall is what the mesh's faces can hold of the truth, and its JDI
//     what the mesh's relief makes of the true outline.
//   "true vertices": a face is damage when the truth is damaged under all three of its
//     vertices, the paper's rule with every vertex coloured right; its loss against the true
//     faces is the rule's own erosion on this mesh, whatever the views see.
// Both keep no exclusion (groove, markers); "true faces, kept" are the true faces the report's
// vertex rule does not exclude (`kept`: the faces an all-red mesh leaves damaged), so their
// loss against the true faces is what the groove and marker exclusions cost.
void PrintOracle(const Comparison& c, const JointResult& r, const FaceSet& kept) {
  const ColoredMesh& mesh = c.mesh;
  FaceSet by_face(mesh.triangles.size(), 0), by_vertices(mesh.triangles.size(), 0);
  double plan_face = 0;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const Eigen::Vector3d a = mesh.positions[t[0]], b = mesh.positions[t[1]],
                          d = mesh.positions[t[2]];
    const Eigen::Vector3d m = (a + b + d) / 3;
    by_face[f] = c.gt_grid.At(m.x(), m.y()) == 1;
    by_vertices[f] = c.gt_grid.At(a.x(), a.y()) == 1 && c.gt_grid.At(b.x(), b.y()) == 1 &&
                     c.gt_grid.At(d.x(), d.y()) == 1;
    if (by_face[f]) {
      const Eigen::Vector2d u = (b - a).head<2>(), v = (d - a).head<2>();
      plan_face += 0.5 * std::abs(u.x() * v.y() - u.y() * v.x());
    }
  }
  FaceSet by_face_kept = by_face;
  for (size_t f = 0; f < by_face_kept.size(); ++f) by_face_kept[f] = by_face[f] && kept[f];
  for (auto [label, d] : {std::pair{"true faces", &by_face},
                          {"true faces, kept", &by_face_kept},
                          {"true vertices", &by_vertices}}) {
    const Score sc = ScoreOf(c, *d);
    std::fprintf(stderr,
                 "%s oracle, %s: recall %.1f %% error %.1f %% 3D area %.0f mm2 (true %.0f, "
                 "%+.1f %%) JDI %.2f (true %.2f)\n",
                 r.name.c_str(), label, 100 * sc.recall, 100 * sc.error, sc.area, sc.truth,
                 sc.truth > 0 ? 100 * (sc.area / sc.truth - 1) : 0.0, sc.jdi, r.truth_jdi);
  }
  std::fprintf(stderr, "%s oracle, true faces seen from above: %.0f mm2 (true %.0f, %+.1f %%)\n",
               r.name.c_str(), plan_face, r.truth_planimetric,
               r.truth_planimetric > 0 ? 100 * (plan_face / r.truth_planimetric - 1) : 0.0);
}

// Top-down comparison at t = 230: green both, red missed, blue false, grey surface.
void WriteDiffPng(const Comparison& c, const LabelGrid& pred, const fs::path& path) {
  const LabelGrid& grid = c.gt_grid;
  cv::Mat img(grid.h, grid.w, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int j = 0; j < grid.h; ++j) {
    for (int i = 0; i < grid.w; ++i) {
      const size_t k = static_cast<size_t>(j) * grid.w + i;
      const int g = grid.label[k], q = pred.label[k];
      cv::Vec3b color(255, 255, 255);
      if (g == 1 && q == 1)
        color = {0, 160, 0};
      else if (g == 1)
        color = {0, 0, 255};
      else if (q == 1)
        color = {255, 0, 0};
      else if (q == 0)
        color = {200, 200, 200};
      img.at<cv::Vec3b>(grid.h - 1 - j, i) = color;
    }
  }
  cv::imwrite(path.string(), img);
}

// Faces whose three vertices are red at t = 230, whatever the exclusions: a missed cell that is
// red there was taken out by an exclusion (the groove, the markers), one that is not was never
// painted red.
FaceSet AllRed230(const ColoredMesh& mesh) {
  FaceSet all_red(mesh.triangles.size(), 0);
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    bool red = true;
    for (const std::uint32_t v : mesh.triangles[f]) {
      red = red && jointdq::quantify::IsDamageColor(mesh.colors[v], 230,
                                                    jointdq::quantify::DamageRule::kRed);
    }
    all_red[f] = red;
  }
  return all_red;
}

// True damage and the share of it missed, by distance from the groove's rim (top-down); for the
// missed cells 0-3 mm beyond the rim that were never red, the fused damage probability there
// (with the true masks painted in: the views' share of red votes) and, where it is under 0.1,
// the height error on each side.
void PrintMissedBeyondRim(const Comparison& c, const LabelGrid& pred) {
  const ColoredMesh& mesh = c.mesh;
  const LabelGrid& grid = c.gt_grid;
  const double edges[] = {0, 1, 2, 3, 5, 10, 20, 1e9};
  double truth[7] = {0}, missed[7] = {0}, missed_red[7] = {0};
  const LabelGrid red_anyway = Rasterize(mesh, AllRed230(mesh), c.lo, c.hi);
  const std::vector<float> share = mesh.damage.empty()
                                       ? std::vector<float>()
                                       : RasterizeVertexValue(mesh, grid, [&](std::uint32_t v) {
                                           return static_cast<double>(mesh.damage[v]);
                                         });
  double share_bins[5] = {0, 0, 0, 0, 0};  // < 0.1, 0.1-0.3, 0.3-0.5, >= 0.5, no surface
  std::vector<double> dz_minus, dz_plus;   // measured - true height there, each side
  for (int j = 0; j < grid.h; ++j) {
    const double d = std::abs(grid.y0 + (j + 0.5) * kCellMm) - c.groove_half;
    int b = 0;
    while (b < 6 && d >= edges[b + 1]) ++b;
    if (d < 0) continue;
    for (int i = 0; i < grid.w; ++i) {
      const size_t k = static_cast<size_t>(j) * grid.w + i;
      if (grid.label[k] != 1) continue;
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
        if (p < 0.1 && !std::isnan(c.mesh_z[k]) && !std::isnan(c.gt_z[k])) {
          const double y = grid.y0 + (j + 0.5) * kCellMm;
          (y > 0 ? dz_plus : dz_minus).push_back(c.mesh_z[k] - c.gt_z[k]);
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
  if (share.empty()) return;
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

// Missed true damage (top-down, off the groove band) by the measured height there: what the
// depression growth (QuantifyOptions::grow_depth_mm) can still reach.
void PrintMissedByHeight(const Comparison& c, const LabelGrid& pred) {
  const LabelGrid& grid = c.gt_grid;
  const double cell_area = kCellMm * kCellMm;
  double bins[5] = {0, 0, 0, 0, 0};  // > -1, -1..-2, -2..-3, < -3, hole
  double gt_area = 0;
  const double groove_half = c.groove_half + 1.0;
  for (int j = 0; j < grid.h; ++j) {
    if (!(std::abs(grid.y0 + (j + 0.5) * kCellMm) > groove_half)) continue;
    for (int i = 0; i < grid.w; ++i) {
      const size_t k = static_cast<size_t>(j) * grid.w + i;
      if (grid.label[k] != 1) continue;
      gt_area += cell_area;
      if (pred.label[k] == 1) continue;
      const float z = c.mesh_z[k];
      bins[std::isnan(z) ? 4 : z > -1 ? 0 : z > -2 ? 1 : z > -3 ? 2 : 3] += cell_area;
    }
  }
  std::fprintf(stderr,
               "top-down true damage off the groove %.0f mm2; missed at measured z > -1: %.0f, "
               "-1..-2: %.0f, -2..-3: %.0f, < -3: %.0f, holes %.0f mm2\n",
               gt_area, bins[0], bins[1], bins[2], bins[3], bins[4]);
}

// The per-joint diagnostics printed after the tables' scores, in their fixed order.
void PrintDiagnostics(const Comparison& c, const JointResult& r, const JointFiles& f,
                      const std::map<std::string, FaceSet>& damage, double groove_width,
                      const FaceSet& kept, const EvalOptions& eo, const fs::path& report_dir) {
  const FaceSet& red230 = damage.at("230");
  const LabelGrid pred = eo.diagnostics ? Rasterize(c.mesh, red230, c.lo, c.hi) : LabelGrid();
  if (eo.diagnostics) {
    PrintDamageOutsideExtent(c, red230);
    PrintTrueDamageBySteepness(c, pred);
    PrintRoughness(c, red230);
    PrintAreaSplit(c, red230, f, groove_width);
  }
  if (eo.vertex_votes) PrintVertexVotes(c, r, red230);
  if (eo.plan_votes) PrintPlanVotes(c, r, damage.at("plan"));
  if (eo.oracle) PrintOracle(c, r, kept);
  if (eo.diagnostics) {
    WriteDiffPng(c, pred, report_dir / "validate_diff.png");
    PrintMissedBeyondRim(c, pred);
    PrintMissedByHeight(c, pred);
    PrintShiftProfile(c.gt_grid, c.gt_z, pred, c.mesh_z);
  }
}

JointResult Evaluate(const fs::path& synth, const fs::path& report_dir, const EvalOptions& eo) {
  JointFiles f = ReadJointFiles(synth, report_dir);
  JointResult r = ReportFacts(synth.filename().string(), f);
  // Damage in the report's frame, with the report's exclusions; the scores below compare it
  // with the truth once the mesh is aligned (face indices do not change).
  // The faces decided by their three vertices and on the plan of the damage (the colour-masked
  // frames fused on the slab plane, reconstruct/plan_fusion.h), each with its own groove rule
  // unless the flags override it; the thresholds as the report decided unless they say.
  const jointdq::quantify::QuantifyOptions reported = ReportQuantifyOptions(f, eo);
  const jointdq::PlanMap plan = jointdq::reconstruct::FuseReconstructionPlan(
      jointdq::reconstruct::ReadReconstructResult(report_dir / "reconstruction"),
      report_dir / "colored", report_dir / "probability", f.mesh, 2, reported.window_x_from - 1,
      reported.window_x_to + 1, eo.plan_cell_mm.value_or(0));
  const bool report_on_plan =
      f.report.value("jdi", nlohmann::json::object()).value("faces_decided_by", "") == "plan";
  jointdq::quantify::QuantifyOptions by_vertices = reported, by_plan = reported;
  if (report_on_plan) {
    by_vertices.groove_rim_mm = jointdq::quantify::QuantifyOptions().groove_rim_mm;
    by_vertices.groove_margin_mm = 0;
  } else {
    by_plan = jointdq::quantify::DecidedOnPlan(reported, nullptr);
  }
  for (auto* o : {&by_vertices, &by_plan}) {
    if (eo.groove_rim_mm) o->groove_rim_mm = *eo.groove_rim_mm;
    if (eo.groove_margin_mm) o->groove_margin_mm = *eo.groove_margin_mm;
  }
  by_vertices.plan = nullptr;
  by_plan.plan = &plan;
  const bool on_plan = eo.plan || (report_on_plan && !eo.vertices);
  const jointdq::quantify::QuantifyOptions base = on_plan ? by_plan : by_vertices;
  const std::map<std::string, FaceSet> damage = DamageByRule(f.mesh, base, by_vertices, by_plan);
  const jointdq::quantify::QuantifyResult areas = jointdq::quantify::Quantify(f.mesh, base);
  r.report_area = areas.damage_area_mm2;
  r.report_planimetric = areas.damage_planimetric_area_mm2;
  const jointdq::quantify::QuantifyResult other =
      jointdq::quantify::Quantify(f.mesh, on_plan ? by_vertices : by_plan);
  r.other_area = other.damage_area_mm2;
  r.other_planimetric = other.damage_planimetric_area_mm2;
  r.decided_on = on_plan ? "plan" : "vertices";
  std::vector<Variant> variants;
  if (eo.prob_sweep && !f.mesh.damage.empty()) variants = ProbabilitySweep(f.mesh, base);
  if (eo.hysteresis && !f.mesh.damage.empty()) {
    for (Variant& v : Hysteresis(f.mesh, base, damage.at("230"))) {
      variants.push_back(std::move(v));
    }
  }
  FaceSet kept;  // for --oracle: the faces the vertex rule does not exclude, in the report's frame
  if (eo.oracle) {
    ColoredMesh all_red = f.mesh;
    for (auto& col : all_red.colors) col = {255, 0, 0};
    jointdq::quantify::QuantifyOptions o = by_vertices;
    o.threshold = 230;
    o.grow_depth_mm = 0;
    kept = DamagedFaces(all_red, o);
  }
  Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
  for (const auto& p : f.gt.positions) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  std::vector<double> report_y;  // each vertex's y in the report's frame
  if (eo.groove_profile) {
    for (const auto& p : f.mesh.positions) report_y.push_back(p.y());
  }
  std::vector<SplitVertex> recipe;
  ColoredMesh split;
  std::vector<Variant> split_variants;
  if (eo.iso_split && !f.mesh.damage.empty()) {
    split = SplitStraddling(f.mesh, &recipe);
    for (double p : {0.3, 0.4, 0.5, 0.6, 0.7}) {
      split_variants.push_back({"split p>=", p, DamagedFaces(split, ByProbability(base, p))});
    }
    const jointdq::quantify::QuantifyResult q =
        jointdq::quantify::Quantify(split, ByProbability(base, 0.5));
    std::fprintf(
        stderr,
        "%s split p>=0.5: report-frame 3D area %.1f plan %.1f mm2 (truth %.1f / %.1f), JDI %.3f\n",
        r.name.c_str(), q.damage_area_mm2, q.damage_planimetric_area_mm2, r.truth_area,
        r.truth_planimetric, q.jdi_percent);
  }
  AlignToTruth(f, lo, hi);
  if (!split.positions.empty()) {
    for (size_t v = 0; v < split.positions.size(); ++v) {
      const SplitVertex& s = recipe[v];
      split.positions[v] = s.w[0] * f.mesh.positions[s.v[0]] + s.w[1] * f.mesh.positions[s.v[1]] +
                           s.w[2] * f.mesh.positions[s.v[2]];
    }
  }
  const double true_groove_width =
      f.scene.value("scene", nlohmann::json::object()).value("groove_width_mm", 0.0);
  Comparison c(f.gt, f.gt_damage, f.mesh, lo, hi, 0.5 * true_groove_width);
  // The report's own areas are in its mm; scoring uses the aligned mesh (same within the scale
  // error), so JDI here is recomputed on the aligned mesh; the report's JDI is printed too.
  for (const auto& [rule, d] : damage) r.by_rule[rule] = ScoreOf(c, d);
  PrintVariants(c, r, variants);
  if (!split.positions.empty()) {
    Comparison cs(f.gt, f.gt_damage, split, lo, hi, 0.5 * true_groove_width);
    PrintVariants(cs, r, split_variants);
  }
  if (eo.groove_profile) PrintGrooveProfile(c, report_y);
  if (eo.diagnostics) {
    c.gt_z = RasterizeHeight(f.gt, c.gt_grid);
    c.mesh_z = RasterizeHeight(f.mesh, c.gt_grid);
  }
  PrintDiagnostics(c, r, f, damage, base.groove_width_mm, kept, eo, report_dir);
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

namespace {

// The flags of validate_eval, one table each for the parser and the usage text.
struct ValueFlag {
  const char* name;
  std::optional<double> EvalOptions::*field;
  const char* help;
};
struct SwitchFlag {
  const char* name;
  bool EvalOptions::*field;
  const char* help;
};

const ValueFlag kValueFlags[] = {
    {"--groove-width-mm", &EvalOptions::groove_width_mm, "sawcut groove width excluded"},
    {"--groove-rim-mm", &EvalOptions::groove_rim_mm, "groove rim (groove at any height)"},
    {"--plan-cell-mm", &EvalOptions::plan_cell_mm, "the plan's cell (default: the mesh's)"},
    {"--groove-margin-mm", &EvalOptions::groove_margin_mm,
     "the groove's exclusion this much beyond each measured edge"},
    {"--groove-max-height-mm", &EvalOptions::groove_max_height_mm,
     "a surface at the groove higher than this is groove (margin 1 mm)"},
    {"--groove-height-margin-mm", &EvalOptions::groove_height_margin_mm,
     "how far beyond the groove's half width that height applies"},
    {"--grow-depth-mm", &EvalOptions::grow_depth_mm, "depression growth depth (0: off)"},
    {"--grow-groove-margin-mm", &EvalOptions::grow_groove_margin_mm,
     "how far beyond the groove's half width the growth stays"},
};
const SwitchFlag kSwitchFlags[] = {
    {"--diagnostics", &EvalOptions::diagnostics,
     "REPORT_DIR/validate_diff.png; where damage is found and missed"},
    {"--prob-sweep", &EvalOptions::prob_sweep,
     "score the fused probability at minimum probabilities 0.2-0.8"},
    {"--hysteresis", &EvalOptions::hysteresis,
     "score the red faces at t = 230 grown over the faces p >= 0.2-0.5 marks"},
    {"--groove-profile", &EvalOptions::groove_profile,
     "print the sawcut groove's cross-section, truth and measured"},
    {"--vertex-votes", &EvalOptions::vertex_votes,
     "score faces with at least 1, 2 or 3 of their vertices red at t = 230"},
    {"--plan-votes", &EvalOptions::plan_votes,
     "score the plan's faces at t = 230 that also have at least 1 or 2 vertices red"},
    {"--iso-split", &EvalOptions::iso_split,
     "score the fused probability's iso-line: faces straddling it split 16-fold"},
    {"--oracle", &EvalOptions::oracle,
     "score the mesh's faces labelled by the truth: the ceiling of any decision on it"},
    {"--vertices", &EvalOptions::vertices,
     "the thresholds' faces decided by their three vertices, whatever the report did"},
    {"--plan", &EvalOptions::plan,
     "the thresholds' faces decided on the plan, whatever the report did"},
};

void PrintUsage(std::FILE* out) {
  std::fprintf(out,
               "usage: validate_eval SYNTH_DIR REPORT_DIR [SYNTH_DIR REPORT_DIR ...] "
               "[--json OUT.json] [flags]\n"
               "       validate_eval paint-truth SYNTH_DIR REPORT_DIR\n"
               "overrides of each report's own quantify settings:\n");
  for (const ValueFlag& f : kValueFlags) {
    std::fprintf(out, "  %-29s %s\n", (std::string(f.name) + " MM").c_str(), f.help);
  }
  std::fprintf(out, "more per joint, on stderr:\n");
  for (const SwitchFlag& f : kSwitchFlags) std::fprintf(out, "  %-29s %s\n", f.name, f.help);
}

struct Args {
  std::vector<std::pair<fs::path, fs::path>> joints;
  fs::path json_out;
  EvalOptions eval;
};

// The joints, --json and the flags in any order; nullopt (after a message) when they do not
// parse.
std::optional<Args> ParseArgs(int argc, char** argv) {
  Args args;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg.rfind("--", 0) != 0) {
      if (a + 1 >= argc) return std::nullopt;  // a SYNTH_DIR without its REPORT_DIR
      args.joints.emplace_back(argv[a], argv[a + 1]);
      ++a;
      continue;
    }
    const bool has_value = a + 1 < argc;
    if (arg == "--json" && has_value) {
      args.json_out = argv[++a];
      continue;
    }
    const auto sw = std::find_if(std::begin(kSwitchFlags), std::end(kSwitchFlags),
                                 [&](const SwitchFlag& f) { return arg == f.name; });
    if (sw != std::end(kSwitchFlags)) {
      args.eval.*(sw->field) = true;
      continue;
    }
    const auto value = std::find_if(std::begin(kValueFlags), std::end(kValueFlags),
                                    [&](const ValueFlag& f) { return arg == f.name; });
    if (value == std::end(kValueFlags) || !has_value) {
      std::fprintf(stderr, "validate_eval: unknown flag or missing value: %s\n", arg.c_str());
      return std::nullopt;
    }
    char* end = nullptr;
    const double v = std::strtod(argv[++a], &end);
    if (end == argv[a] || *end != '\0' || !std::isfinite(v)) {
      std::fprintf(stderr, "validate_eval: %s needs a number (got '%s')\n", arg.c_str(), argv[a]);
      return std::nullopt;
    }
    args.eval.*(value->field) = v;
  }
  if (args.joints.empty()) return std::nullopt;
  return args;
}

// A row's cells for one rule: recall and error in %, then the JDI (or |JDI - true JDI|).
void PrintCells(double recall_percent, double error_percent, double jdi) {
  std::printf(" %6.1f %6.1f %7.2f |", recall_percent, error_percent, jdi);
}
void PrintEmptyCells() { std::printf(" %6s %6s %7s |", "-", "-", "-"); }

constexpr const char* kRules[] = {"190", "210", "230", "250", "fused", "vert", "plan"};

// Table 2: per joint and rule recall, error and JDI, then their mean and the pooled recall and
// error over all the joints' true damage.
void PrintTable2(const std::vector<JointResult>& results) {
  std::printf("\nTable 2: 3D damage against ground truth (label transfer on the slab plane)\n");
  std::printf("%-14s %-9s %9s |", "joint", "surface", "true JDI");
  for (const char* rule : kRules) std::printf(" %-22s|", (std::string("t=") + rule).c_str());
  std::printf(" verdict\n%-14s %-9s %9s |", "", "", "%");
  for (size_t i = 0; i < std::size(kRules); ++i)
    std::printf(" %6s %6s %7s |", "R %", "E %", "JDI %");
  std::printf("\n");
  for (const JointResult& r : results) {
    std::printf("%-14s %-9s %9.2f |", r.name.c_str(), r.surface.c_str(), r.truth_jdi);
    for (const char* rule : kRules) {
      auto it = r.by_rule.find(rule);
      if (it == r.by_rule.end()) {
        PrintEmptyCells();
      } else {
        PrintCells(100 * it->second.recall, 100 * it->second.error, it->second.jdi);
      }
    }
    const bool agree = r.truth_ok == r.decided_ok;
    std::printf(" %s (report JDI %.2f)\n", agree ? "agrees" : "DISAGREES", r.decided_jdi);
  }
  std::printf("%-14s %-9s %9s |", "mean", "", "");
  for (const char* rule : kRules) {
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
      PrintEmptyCells();
    } else {
      PrintCells(100 * R / n, 100 * E / n, d / n);
    }
  }
  std::printf(" (last column: mean |JDI - true JDI|)\n");
  // Pooled: every joint's damage counts by its area (a 94 mm2 joint weighs what its area does).
  std::printf("%-14s %-9s %9s |", "pooled", "", "");
  for (const char* rule : kRules) {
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
      PrintEmptyCells();
    }
  }
  std::printf(" (over all the joints' true damaged area)\n");
}

// Means per surface at t = 230 and for the fused probability, then how often the report's
// accept/reject verdict agrees with the truth's.
void PrintBySurface(const std::vector<JointResult>& results) {
  std::map<std::string, std::vector<const JointResult*>> by_surface;
  for (const JointResult& r : results) by_surface[r.surface].push_back(&r);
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
  int verdict_agree = 0;
  double max_jdi_diff = 0;
  for (const JointResult& r : results) {
    verdict_agree += r.truth_ok == r.decided_ok;
    max_jdi_diff = std::max(max_jdi_diff, std::abs(r.decided_jdi - r.truth_jdi));
  }
  std::printf(
      "\naccept/reject agrees with the truth on %d of %zu joints; largest |JDI - true JDI| "
      "of the deciding JDI: %.2f points\n",
      verdict_agree, results.size(), max_jdi_diff);
}

// The report's damaged area both ways against the truth's: the 3D surface (the paper's, the
// JDI's) and the planimetric area (seen from above).
void PrintAreas(const std::vector<JointResult>& results) {
  const std::string on = results.empty() ? "vertices" : results.front().decided_on;
  const std::string other = on == "plan" ? "vertices" : "plan";
  std::printf(
      "\ndamaged area, report against truth (mm2; error = report / truth - 1); faces decided "
      "on the %s, then on the %s\n%-14s %9s %9s %8s | %9s %9s %8s || %9s %8s | %9s %8s\n",
      on.c_str(), other.c_str(), "joint", "true 3D", "report", "error", "true plan", "report",
      "error", "3D", "error", "plan", "error");
  double e[4] = {0, 0, 0, 0};
  int n = 0;
  for (const JointResult& r : results) {
    const double d[4] = {
        r.report_area / r.truth_area - 1, r.report_planimetric / r.truth_planimetric - 1,
        r.other_area / r.truth_area - 1, r.other_planimetric / r.truth_planimetric - 1};
    std::printf(
        "%-14s %9.1f %9.1f %7.1f%% | %9.1f %9.1f %7.1f%% || %9.1f %7.1f%% | %9.1f %7.1f%%\n",
        r.name.c_str(), r.truth_area, r.report_area, 100 * d[0], r.truth_planimetric,
        r.report_planimetric, 100 * d[1], r.other_area, 100 * d[2], r.other_planimetric,
        100 * d[3]);
    if (std::all_of(std::begin(d), std::end(d), [](double v) { return std::isfinite(v); })) {
      for (int k = 0; k < 4; ++k) e[k] += std::abs(d[k]);
      ++n;
    }
  }
  if (n > 0) {
    std::printf(
        "%-14s %9s %9s %7.1f%% | %9s %9s %7.1f%% || %9s %7.1f%% | %9s %7.1f%%  (mean "
        "|error|)\n",
        "mean", "", "", 100 * e[0] / n, "", "", 100 * e[1] / n, "", 100 * e[2] / n, "",
        100 * e[3] / n);
  }
}

// Table 3: the report's time per stage and the run's peak memory, per joint and mean (the
// peak is that of the last `jointdq run` into the report, which may have reused stages).
void PrintTable3(const std::vector<JointResult>& results) {
  std::printf(
      "\nTable 3: time per stage (s), peak memory (GB)\n%-14s %7s %7s %8s %12s %9s %7s %8s "
      "%6s %7s\n",
      "joint", "frames", "frames", "segment", "reconstruct", "quantify", "report", "total", "reg.",
      "peak");
  std::map<std::string, double> mean;
  double peak_sum = 0, peak_max = 0;
  for (const JointResult& r : results) {
    auto t = [&](const char* k) { return r.timings.count(k) ? r.timings.at(k) : 0.0; };
    std::printf("%-14s %7d %7.1f %8.1f %12.1f %9.1f %7.1f %8.1f %3d/%-2d %7.2f\n", r.name.c_str(),
                r.frames, t("frames"), t("segment"), t("reconstruct"), t("quantify"), t("report"),
                t("total"), r.registered, r.frames, r.peak_memory_mb / 1024);
    for (const auto& [k, v] : r.timings) mean[k] += v / results.size();
    peak_sum += r.peak_memory_mb / 1024;
    peak_max = std::max(peak_max, r.peak_memory_mb / 1024);
  }
  auto m = [&](const char* k) { return mean.count(k) ? mean.at(k) : 0.0; };
  std::printf("%-14s %7s %7.1f %8.1f %12.1f %9.1f %7.1f %8.1f %6s %7.2f (largest %.2f)\n", "mean",
              "", m("frames"), m("segment"), m("reconstruct"), m("quantify"), m("report"),
              m("total"), "", peak_sum / results.size(), peak_max);
}

void WriteResultsJson(const std::vector<JointResult>& results, const fs::path& path) {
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
                 {"truth_damage_planimetric_area_mm2", r.truth_planimetric},
                 {"report_damage_area_mm2", r.report_area},
                 {"report_damage_planimetric_area_mm2", r.report_planimetric},
                 {"report_jdi_percent", r.decided_jdi},
                 {"verdict_agrees", r.truth_ok == r.decided_ok},
                 {"rules", rules_json},
                 {"timings_s", r.timings},
                 {"peak_memory_mb", r.peak_memory_mb}});
  }
  std::ofstream(path) << j.dump(2) << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "paint-truth") == 0) return PaintTruth(argv[2], argv[3]);
  if (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    PrintUsage(stdout);
    return 0;
  }
  const std::optional<Args> args = ParseArgs(argc, argv);
  if (!args) {
    PrintUsage(stderr);
    return 2;
  }
  std::vector<JointResult> results;
  for (const auto& [synth, report] : args->joints) {
    try {
      results.push_back(Evaluate(synth, report, args->eval));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "validate_eval: %s\n", e.what());
      return 1;
    }
  }
  PrintTable2(results);
  PrintBySurface(results);
  PrintAreas(results);
  PrintTable3(results);
  if (!args->json_out.empty()) WriteResultsJson(results, args->json_out);
  return 0;
}
