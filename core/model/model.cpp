#include "core/model/model.hpp"

namespace icocal {

Params Calibration::toParams() const {
  Params p;
  p << S(0, 0), S(0, 1), S(0, 2), S(1, 1), S(1, 2), S(2, 2), O(0), O(1), O(2);
  return p;
}

Calibration Calibration::fromParams(const Params& p) {
  Calibration c;
  c.S << p(0), p(1), p(2),  //
      p(1), p(3), p(4),     //
      p(2), p(4), p(5);
  c.O << p(6), p(7), p(8);
  return c;
}

}  // namespace icocal
