#include "reconstruct/joint_line.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace jointdq::reconstruct {
namespace {

struct GrooveColumn {
  int x;         // grid column
  int line_row;  // the row the joint line crosses it at
};

// A cell of the groove's cross-section: missing, or more than `rim` (< 0) off the slab.
bool InGroove(const cv::Mat& h, int x, int y, float rim) {
  const float v = h.at<float>(y, x);
  return std::isnan(v) || std::abs(v) >= -rim;
}

// Each rim of the groove's cross-section [lo, hi] (row offsets from the line, `start` inside it)
// measured again over the columns whose slab just beyond that rim is sound. Raveling and spalls
// hug the joint: where a column's rim is damaged its surface stays more than `rim` down past the
// sawcut's wall, so over all the columns the share "in the groove" falls off slowly outside the
// wall, and the half-way crossing lies up to a millimetre beyond it (joint 7203: 8.72 mm wide
// against 8.02). A column is sound beyond a rim when, from the second to the (1 + span)-th cell
// past it, all but one cell are reconstructed and within `rim` of the slab; the rim moves to
// where more than half the sound columns are still in the groove. One pass only: a second one,
// testing soundness from the new rim, keeps only the columns whose wall lies inside it and walks
// the rim inwards. A side with too few sound columns keeps its rim.
void MeasureRimsOverSoundColumns(const cv::Mat& h, const std::vector<GrooveColumn>& columns,
                                 float rim, int span, int start, int& lo, int& hi) {
  const size_t min_sound = std::max<size_t>(20, columns.size() / 10);
  const int lo_all = lo, hi_all = hi;
  for (const int side : {-1, 1}) {
    const int edge = side > 0 ? hi_all : lo_all;
    std::vector<GrooveColumn> sound;
    for (const GrooveColumn& column : columns) {
      int unsound = 0;
      for (int k = 2; k <= 1 + span; ++k) {
        const int y = column.line_row + edge + side * k;
        unsound += y < 0 || y >= h.rows || InGroove(h, column.x, y, rim);
      }
      if (unsound <= 1) sound.push_back(column);
    }
    if (sound.size() < min_sound) continue;
    auto mostly_in_groove = [&](int d) {
      size_t in = 0;
      for (const GrooveColumn& column : sound) {
        const int y = column.line_row + d;
        in += y >= 0 && y < h.rows && InGroove(h, column.x, y, rim);
      }
      return 2 * in > sound.size();
    };
    if (!mostly_in_groove(start)) continue;
    int e = start;
    while (e != edge + side && mostly_in_groove(e + side)) e += side;
    (side > 0 ? hi : lo) = e;
  }
}

// A groove candidate in one grid column.
struct Candidate {
  Eigen::Vector2d point;  // groove centre in this column
  double width;           // rim to rim
  int column;
};

struct Candidates {
  std::vector<Candidate> points;
  int columns = 0;  // grid columns with at least one candidate
};

// The groove candidates of every column of `h` (DetectJointLine, first step).
Candidates FindCandidates(const cv::Mat& h, const DenseResult& dense, float rim, double depth,
                          double max_width) {
  Candidates found;
  std::vector<Candidate>& points = found.points;
  const int min_hole_cells = std::max(2, static_cast<int>(std::ceil(0.5 * depth / dense.cell)));
  for (int x = 0; x < h.cols; ++x) {
    // Every run of cells below the rim level (or missing) between two cells back at slab level
    // is a groove candidate when it is no wider than a sawcut and either reaches `depth` below
    // the slab or is mostly missing: a deep, narrow groove often hides its floor and a wall
    // from most views, and beside a spall the floor may be the only part seen.
    bool any = false;
    int y = 0;
    while (y < h.rows) {
      const float v0 = h.at<float>(y, x);
      if (!std::isnan(v0) && v0 >= rim) {
        ++y;
        continue;
      }
      const int lo = y;
      int deep = 0, missing = 0;
      while (y < h.rows) {
        const float v = h.at<float>(y, x);
        if (!std::isnan(v) && v >= rim) break;
        if (std::isnan(v))
          ++missing;
        else if (v < -depth)
          ++deep;
        ++y;
      }
      const int hi = y - 1;
      if (lo == 0 || y == h.rows) continue;  // no rim inside the grid
      const int cells = hi - lo + 1;
      // Wider than a sawcut: a spall runs into the groove here and would pull the centre aside.
      if (cells * dense.cell > max_width) continue;
      if (deep == 0 && !(2 * missing >= cells && cells >= min_hole_cells)) continue;
      points.push_back(
          {Eigen::Vector2d(dense.x0 + x * dense.cell, dense.y0 + 0.5 * (lo + hi) * dense.cell),
           cells * dense.cell, x});
      any = true;
    }
    found.columns += any;
  }
  return found;
}

// The candidates within `tol` of the line y = slope x + offset, by index. Support counts grid
// columns, not candidates: a column with a hole beside the groove must not vote twice. Each
// agreeing column keeps its candidate nearest the line.
std::vector<int> ColumnInliers(const std::vector<Candidate>& points, int grid_columns, double slope,
                               double offset, double tol) {
  std::vector<int> best_in_column(static_cast<size_t>(grid_columns), -1);
  std::vector<double> residual(static_cast<size_t>(grid_columns), 0);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d& p = points[i].point;
    const double res = std::abs(p.y() - slope * p.x() - offset) / std::sqrt(1 + slope * slope);
    const size_t c = static_cast<size_t>(points[i].column);
    if (res < tol && (best_in_column[c] < 0 || res < residual[c])) {
      best_in_column[c] = static_cast<int>(i);
      residual[c] = res;
    }
  }
  std::vector<int> inliers;
  for (int i : best_in_column) {
    if (i >= 0) inliers.push_back(i);
  }
  return inliers;
}

// The inliers of the RANSAC line with the most (tolerance 4 cells; 500 samples from a fixed
// seed, so the same height map always gives the same line).
std::vector<int> RansacInliers(const std::vector<Candidate>& points, int grid_columns,
                               double cell) {
  const double tol = 4 * cell;
  std::uint64_t state = 88172645463325252ull;  // xorshift: deterministic
  auto next = [&] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  std::vector<int> best;
  for (int it = 0; it < 500; ++it) {
    const auto& a = points[next() % points.size()].point;
    const auto& b = points[next() % points.size()].point;
    if (std::abs(b.x() - a.x()) < 20 * cell) continue;
    const double slope = (b.y() - a.y()) / (b.x() - a.x());
    if (std::abs(slope) > 1) continue;  // x was already chosen along the joint
    std::vector<int> inliers =
        ColumnInliers(points, grid_columns, slope, a.y() - slope * a.x(), tol);
    if (inliers.size() > best.size()) best = std::move(inliers);
  }
  return best;
}

// The least-squares line through the inliers into line.slope and line.offset; false (and the
// line untouched) when they do not determine one.
bool FitLine(const std::vector<Candidate>& points, const std::vector<int>& inliers,
             JointLine& line) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int i : inliers) {
    const auto& p = points[static_cast<size_t>(i)].point;
    sx += p.x();
    sy += p.y();
    sxx += p.x() * p.x();
    sxy += p.x() * p.y();
  }
  const double m = static_cast<double>(inliers.size());
  const double denom = m * sxx - sx * sx;
  if (denom <= 0) return false;
  line.slope = (m * sxy - sx * sy) / denom;
  line.offset = (sy - line.slope * sx) / m;
  return true;
}

// The groove's cross-section over the agreeing columns: at each offset across the line, the
// share of columns whose cell there is missing or more than depth / 2 off the slab (inside a
// deep groove the sweep also finds false heights, some at slab level or above it, which
// split the groove into several candidates and move their centres). The groove is the run
// of offsets around the line where more than half the columns say so; the line moves to its
// centre and the width, returned, is its extent across the line. This also ignores the few
// noisy cells at a rim that would end one column's run early or late. Nothing when the groove
// is not bounded on both sides within max_width.
std::optional<double> CrossSectionWidth(const cv::Mat& h, const DenseResult& dense,
                                        const std::vector<Candidate>& points,
                                        const std::vector<int>& inliers, float rim, double depth,
                                        double max_width, JointLine& line) {
  const int reach = static_cast<int>(std::ceil(max_width / dense.cell));
  std::vector<GrooveColumn> agreeing;
  for (int i : inliers) {
    const int x = points[static_cast<size_t>(i)].column;
    const double y_line = line.slope * (dense.x0 + x * dense.cell) + line.offset;
    agreeing.push_back({x, static_cast<int>(std::lround((y_line - dense.y0) / dense.cell))});
  }
  std::vector<int> inside(static_cast<size_t>(2 * reach + 1), 0), seen(inside.size(), 0);
  for (const GrooveColumn& column : agreeing) {
    for (int d = -reach; d <= reach; ++d) {
      const int y = column.line_row + d;
      if (y < 0 || y >= h.rows) continue;
      ++seen[static_cast<size_t>(d + reach)];
      inside[static_cast<size_t>(d + reach)] += InGroove(h, column.x, y, rim);
    }
  }
  auto groove_at = [&](int d) {
    const size_t k = static_cast<size_t>(d + reach);
    return seen[k] > 0 && 2 * inside[k] > seen[k];
  };
  int start = 0;  // the groove offset nearest the line
  while (std::abs(start) <= reach && !groove_at(start)) start = start > 0 ? -start : 1 - start;
  if (std::abs(start) > reach) return std::nullopt;
  int lo = start, hi = start;
  while (lo - 1 >= -reach && groove_at(lo - 1)) --lo;
  while (hi + 1 <= reach && groove_at(hi + 1)) ++hi;
  if (lo <= -reach || hi >= reach) return std::nullopt;
  MeasureRimsOverSoundColumns(h, agreeing, rim, static_cast<int>(std::ceil(depth / dense.cell)),
                              start, lo, hi);
  const double cos_angle = 1 / std::sqrt(1 + line.slope * line.slope);
  line.offset += 0.5 * (lo + hi) * dense.cell;
  return (hi - lo + 1) * dense.cell * cos_angle;
}

}  // namespace

JointLine DetectJointLine(const DenseResult& dense, double depth, double max_width) {
  JointLine line;
  const cv::Mat& h = dense.groove_height.empty() ? dense.height : dense.groove_height;
  const float rim = static_cast<float>(-depth / 2);
  const Candidates candidates = FindCandidates(h, dense, rim, depth, max_width);
  const std::vector<Candidate>& points = candidates.points;
  line.candidates = candidates.columns;
  if (points.size() < 20) return line;
  const std::vector<int> best = RansacInliers(points, h.cols, dense.cell);
  if (best.size() < 20 || best.size() < 0.3 * candidates.columns) return line;
  if (!FitLine(points, best, line)) return line;
  line.support = static_cast<int>(best.size());
  if (const std::optional<double> width =
          CrossSectionWidth(h, dense, points, best, rim, depth, max_width, line)) {
    line.width = *width;
  } else {
    // No bounded cross-section: the median of the agreeing candidates' own widths.
    std::vector<double> widths;
    for (int i : best) widths.push_back(points[static_cast<size_t>(i)].width);
    std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
    line.width = widths[widths.size() / 2];
  }
  line.found = true;
  return line;
}

}  // namespace jointdq::reconstruct
