#include "geometry/sim2.h"

#include <Eigen/LU>
#include <nlohmann/json.hpp>

#include <cmath>

#include "core/error.h"

namespace tbv {

Sim2::Sim2(const Eigen::Matrix2d& R, const Eigen::Vector2d& t, double s, const std::string& where)
    : R_(R), t_(t), s_(s) {
  TBV_CHECK(std::isfinite(s) && s != 0.0, where, "Sim(2) scale must be finite and non-zero, got {}", s);
  TBV_CHECK(R.allFinite() && t.allFinite(), where, "Sim(2) has non-finite values");
  const double orthogonality = (R * R.transpose() - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff();
  TBV_CHECK(orthogonality < 1e-6 && R.determinant() > 0, where, "Sim(2) R is not a rotation matrix");
}

Sim2 Sim2::from_json_text(const std::string& text, const std::string& where) {
  try {
    const nlohmann::json json = nlohmann::json::parse(text);
    const auto r = json.at("R").get<std::vector<double>>();
    const auto t = json.at("t").get<std::vector<double>>();
    const double s = json.at("s").get<double>();
    TBV_CHECK(r.size() == 4, where, "\"R\" must have 4 numbers, has {}", r.size());
    TBV_CHECK(t.size() == 2, where, "\"t\" must have 2 numbers, has {}", t.size());
    Eigen::Matrix2d R;
    R << r[0], r[1], r[2], r[3];  // row-major, as the AV2 API flattens it
    return Sim2(R, Eigen::Vector2d(t[0], t[1]), s, where);
  } catch (const nlohmann::json::exception& e) {
    fail(where, "malformed Sim(2) JSON: {}", e.what());
  }
}

}  // namespace tbv
