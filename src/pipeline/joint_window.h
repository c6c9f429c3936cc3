// The stretch of joint an inspection measures (QuantifyOptions::window_x_from / window_x_to).
// The JDI divides the damaged area by L x 3 Dmax, L the observed sawcut length (the paper: a
// video of a 500 mm portion of the joint). A handheld sweep's frames see well past both ends of
// the stretch it films, so the reconstructed joint is longer than L; jointdq measures the L mm
// of it that the inspection is about.
#pragma once

#include <limits>
#include <string>

namespace jointdq::reconstruct {
struct ReconstructResult;
}

namespace jointdq::pipeline {

struct JointWindow {
  double x_from_mm = -std::numeric_limits<double>::infinity();
  double x_to_mm = std::numeric_limits<double>::infinity();
  // "markers": centred on the scale markers; "camera path": centred on the middle of the
  // registered cameras' path along the joint; "option": given; "whole mesh": no window.
  std::string source = "whole mesh";
};

// L = `length_mm` of joint (x, slab frame, mm) centred on the scale markers laid beside it (the
// mean of their centres along the joint), or, with no markers, on the middle of the registered
// cameras' path along the joint. Neither: the whole mesh.
[[nodiscard]] JointWindow ChooseJointWindow(const reconstruct::ReconstructResult& recon,
                                            double length_mm);

}  // namespace jointdq::pipeline
