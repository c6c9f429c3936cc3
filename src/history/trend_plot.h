// The trend plot of a joint's history: JDI (%) and damaged area (mm2) against inspection date.
#pragma once

#include <filesystem>
#include <vector>

#include "history/history.h"

namespace jointdq::history {

inline constexpr int kTrendPlotWidth = 1200;  // pixels
inline constexpr int kTrendPlotHeight = 860;  // pixels

// A PNG (kTrendPlotWidth x kTrendPlotHeight, 8-bit BGR) with two panels sharing a date axis
// (spaced in proportion to the days between inspections): JDI (%) with the acceptance line at
// `accept_below_percent`, each inspection marked green (acceptable) or red (not), and the damaged
// area (mm2). The title names the joint. Throws InputError when `inspections` is empty, mixes
// joints, or holds an invalid date or value.
[[nodiscard]] std::vector<unsigned char> RenderTrendPlotPng(
    const std::vector<Inspection>& inspections, double accept_below_percent = 3.0);

// Renders the plot and writes it atomically to `png` (which must end in .png): on any error
// nothing is written and an existing file is left as it was.
void WriteTrendPlot(const std::filesystem::path& png, const std::vector<Inspection>& inspections,
                    double accept_below_percent = 3.0);

}  // namespace jointdq::history
