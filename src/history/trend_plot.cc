#include "history/trend_plot.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace jointdq::history {
namespace {

namespace fs = std::filesystem;

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kAxisText(60, 60, 60);
const cv::Scalar kJdiLine(160, 80, 20);     // dark blue
const cv::Scalar kAreaLine(20, 110, 200);   // orange-brown
const cv::Scalar kAcceptable(40, 160, 40);  // green
const cv::Scalar kRejected(30, 30, 210);    // red
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// Hershey fonts draw printable ASCII only.
std::string Printable(const std::string& s) {
  std::string out;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    out += (u >= 32 && u < 127) ? c : '?';
  }
  return out;
}

int DayNumber(const std::string& date) {
  ValidateInspectionDate(date);
  const std::chrono::year_month_day ymd{
      std::chrono::year(std::stoi(date.substr(0, 4))),
      std::chrono::month(static_cast<unsigned>(std::stoi(date.substr(5, 2)))),
      std::chrono::day(static_cast<unsigned>(std::stoi(date.substr(8, 2))))};
  return std::chrono::sys_days(ymd).time_since_epoch().count();
}

std::string DateOfDay(int day) {
  const std::chrono::year_month_day ymd{std::chrono::sys_days(std::chrono::days(day))};
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%04d-%02u-%02u", static_cast<int>(ymd.year()),
                static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()));
  return buf;
}

// A tick step of 1, 2 or 5 x 10^k giving about `ticks` intervals over `range`.
double NiceStep(double range, int ticks) {
  const double raw = range / ticks;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * mag;
}

std::string TickLabel(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

void PutText(cv::Mat& img, const std::string& text, cv::Point org, double scale,
             const cv::Scalar& colour, int thickness = 1) {
  cv::putText(img, Printable(text), org, kFont, scale, colour, thickness, cv::LINE_AA);
}

int TextWidth(const std::string& text, double scale, int thickness = 1) {
  int baseline = 0;
  return cv::getTextSize(Printable(text), kFont, scale, thickness, &baseline).width;
}

void DashedLine(cv::Mat& img, cv::Point a, cv::Point b, const cv::Scalar& colour, int thickness) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  constexpr double kDash = 10, kGap = 6;
  for (double t = 0; t < len; t += kDash + kGap) {
    const double t1 = std::min(len, t + kDash);
    const cv::Point p(static_cast<int>(a.x + (b.x - a.x) * t / len),
                      static_cast<int>(a.y + (b.y - a.y) * t / len));
    const cv::Point q(static_cast<int>(a.x + (b.x - a.x) * t1 / len),
                      static_cast<int>(a.y + (b.y - a.y) * t1 / len));
    cv::line(img, p, q, colour, thickness, cv::LINE_AA);
  }
}

// The date axis shared by both panels: day numbers to pixel columns.
struct DateAxis {
  double first_day, last_day;  // the ends of the axis (padded)
  int left, right;             // pixel columns
  int X(int day) const {
    return static_cast<int>(
        std::lround(left + (right - left) * (day - first_day) / (last_day - first_day)));
  }
};

// One panel: a y range in data units mapped to pixel rows [top, bottom].
struct Panel {
  int top, bottom;
  double y_max, step;
  int Y(double v) const {
    return static_cast<int>(std::lround(bottom - (bottom - top) * v / y_max));
  }
};

Panel MakePanel(int top, int bottom, double data_max) {
  const double top_value = data_max > 0 ? data_max * 1.12 : 1.0;
  const double step = NiceStep(top_value, 5);
  return {top, bottom, std::ceil(top_value / step - 1e-9) * step, step};
}

void DrawPanelFrame(cv::Mat& img, const Panel& p, const DateAxis& x, const std::string& label) {
  for (double v = 0; v <= p.y_max + p.step * 1e-6; v += p.step) {
    const int y = p.Y(v);
    cv::line(img, {x.left, y}, {x.right, y}, kGrid, 1);
    const std::string t = TickLabel(v, p.step);
    PutText(img, t, {x.left - 10 - TextWidth(t, 0.45), y + 5}, 0.45, kAxisText);
  }
  cv::rectangle(img, cv::Point(x.left, p.top), cv::Point(x.right, p.bottom), kBlack, 1);
  PutText(img, label, {x.left, p.top - 10}, 0.55, kBlack, 1);
}

void DrawDateTicks(cv::Mat& img, const DateAxis& x, const Panel& upper, const Panel& lower,
                   const std::vector<int>& days) {
  // Label every inspection when they are few, else about seven evenly spaced dates.
  std::vector<int> ticks;
  std::vector<int> distinct = days;
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  if (distinct.size() <= 8) {
    ticks = distinct;
  } else {
    const double span = x.last_day - x.first_day;
    for (int i = 0; i <= 6; ++i) {
      ticks.push_back(static_cast<int>(std::lround(x.first_day + span * (0.04 + 0.92 * i / 6))));
    }
  }
  int last_label_right = -1000;
  for (const int day : ticks) {
    const int px = x.X(day);
    for (const Panel* p : {&upper, &lower}) {
      cv::line(img, {px, p->top + 1}, {px, p->bottom - 1}, kGrid, 1);
      cv::line(img, {px, p->bottom}, {px, p->bottom + 5}, kBlack, 1);
    }
    const std::string label = DateOfDay(day);
    const int w = TextWidth(label, 0.45);
    if (px - w / 2 < last_label_right + 8) continue;  // would overlap the previous label
    PutText(img, label, {px - w / 2, lower.bottom + 22}, 0.45, kAxisText);
    last_label_right = px + w / 2;
  }
}

void CheckInspections(const std::vector<Inspection>& inspections, double accept_below_percent) {
  if (inspections.empty()) throw InputError("trend plot: no inspections to plot");
  if (!std::isfinite(accept_below_percent) || accept_below_percent <= 0) {
    throw InputError("trend plot: the acceptance limit must be a positive JDI %");
  }
  for (const Inspection& in : inspections) {
    if (in.joint_id != inspections.front().joint_id) {
      throw InputError("trend plot: inspections of more than one joint ('" +
                       inspections.front().joint_id + "', '" + in.joint_id + "')");
    }
    ValidateInspectionDate(in.date);
    if (!std::isfinite(in.jdi_percent) || in.jdi_percent < 0 ||
        !std::isfinite(in.damage_area_mm2) || in.damage_area_mm2 < 0) {
      throw InputError("trend plot: the inspection of " + in.date +
                       " has a JDI or damage area that is not a finite number >= 0");
    }
  }
}

cv::Mat RenderTrendPlot(const std::vector<Inspection>& inspections, double accept_below_percent) {
  CheckInspections(inspections, accept_below_percent);
  std::vector<size_t> order(inspections.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return inspections[a].date < inspections[b].date; });
  std::vector<int> days;
  double max_jdi = accept_below_percent, max_area = 0;
  for (const size_t i : order) {
    days.push_back(DayNumber(inspections[i].date));
    max_jdi = std::max(max_jdi, inspections[i].jdi_percent);
    max_area = std::max(max_area, inspections[i].damage_area_mm2);
  }

  cv::Mat img(kTrendPlotHeight, kTrendPlotWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  const Inspection& latest = inspections[order.back()];
  PutText(img, "Joint " + latest.joint_id + ": JDI and damaged area over time", {90, 36}, 0.8,
          kBlack, 2);
  std::string subtitle = inspections.size() == 1
                             ? "1 inspection, " + DateOfDay(days.front())
                             : std::to_string(inspections.size()) + " inspections, " +
                                   DateOfDay(days.front()) + " to " + DateOfDay(days.back());
  if (!latest.site.empty()) subtitle = "site " + latest.site + ", " + subtitle;
  PutText(img, subtitle, {90, 62}, 0.5, kAxisText);

  const int span_days = days.back() - days.front();
  const double pad = span_days == 0 ? 3.0 : std::max(1.0, 0.05 * span_days);
  const DateAxis x{days.front() - pad, days.back() + pad, 90, kTrendPlotWidth - 40};
  const Panel jdi = MakePanel(110, 470, max_jdi);
  const Panel area = MakePanel(540, 790, max_area);
  DrawPanelFrame(img, jdi, x, "JDI (%)");
  DrawPanelFrame(img, area, x, "damaged area (mm2)");
  DrawDateTicks(img, x, jdi, area, days);

  // The acceptance limit.
  const int accept_y = jdi.Y(accept_below_percent);
  DashedLine(img, {x.left, accept_y}, {x.right, accept_y}, kRejected, 2);
  char accept_label[64];
  std::snprintf(accept_label, sizeof(accept_label), "acceptance limit %g %%", accept_below_percent);
  PutText(img, accept_label, {x.right - TextWidth(accept_label, 0.45) - 6, accept_y - 8}, 0.45,
          kRejected);

  // Series.
  std::vector<cv::Point> jdi_pts, area_pts;
  for (size_t k = 0; k < order.size(); ++k) {
    const Inspection& in = inspections[order[k]];
    jdi_pts.emplace_back(x.X(days[k]), jdi.Y(in.jdi_percent));
    area_pts.emplace_back(x.X(days[k]), area.Y(in.damage_area_mm2));
  }
  cv::polylines(img, jdi_pts, false, kJdiLine, 2, cv::LINE_AA);
  cv::polylines(img, area_pts, false, kAreaLine, 2, cv::LINE_AA);
  for (size_t k = 0; k < order.size(); ++k) {
    const Inspection& in = inspections[order[k]];
    cv::circle(img, jdi_pts[k], 6, in.acceptable ? kAcceptable : kRejected, cv::FILLED,
               cv::LINE_AA);
    cv::circle(img, jdi_pts[k], 6, kBlack, 1, cv::LINE_AA);
    cv::rectangle(img, area_pts[k] - cv::Point(4, 4), area_pts[k] + cv::Point(4, 4), kAreaLine,
                  cv::FILLED);
  }

  // Legend, in the JDI panel's top-left corner.
  const cv::Point legend(x.left + 12, jdi.top + 20);
  cv::circle(img, legend, 6, kAcceptable, cv::FILLED, cv::LINE_AA);
  PutText(img, "acceptable", legend + cv::Point(12, 5), 0.45, kBlack);
  cv::circle(img, legend + cv::Point(120, 0), 6, kRejected, cv::FILLED, cv::LINE_AA);
  PutText(img, "not acceptable", legend + cv::Point(132, 5), 0.45, kBlack);
  PutText(img, "inspection date", {kTrendPlotWidth / 2 - 60, kTrendPlotHeight - 22}, 0.5,
          kAxisText);
  return img;
}

}  // namespace

std::vector<unsigned char> RenderTrendPlotPng(const std::vector<Inspection>& inspections,
                                              double accept_below_percent) {
  const cv::Mat img = RenderTrendPlot(inspections, accept_below_percent);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw InputError("trend plot: PNG encoding failed");
  return png;
}

void WriteTrendPlot(const fs::path& png, const std::vector<Inspection>& inspections,
                    double accept_below_percent) {
  std::string ext = png.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext != ".png") throw FileError(png, "the trend plot must be a .png file");
  const std::vector<unsigned char> bytes = RenderTrendPlotPng(inspections, accept_below_percent);
  WriteFileAtomically(png, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace jointdq::history
