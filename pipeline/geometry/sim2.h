#pragma once
// 2-D similarity in the AV2 convention: p_img = s * (R * p_city + t). Note the order: translate
// and rotate first, then scale (not s*R*p + t). Used for city -> ground-raster cells.
#include <Eigen/Core>

#include <string>

namespace tbv {

class Sim2 {
 public:
  Sim2() : R_(Eigen::Matrix2d::Identity()), t_(Eigen::Vector2d::Zero()), s_(1.0) {}
  /// Throws tbv::Error(where, ...) if s is zero or not finite, or R is not a rotation.
  Sim2(const Eigen::Matrix2d& R, const Eigen::Vector2d& t, double s, const std::string& where = {});

  /// Parses `{"R": [r00, r01, r10, r11], "t": [tx, ty], "s": s}` (numbers may be integers).
  static Sim2 from_json_text(const std::string& text, const std::string& where);

  Eigen::Vector2d apply(const Eigen::Vector2d& p) const { return s_ * (R_ * p + t_); }
  Eigen::Vector2d apply_inverse(const Eigen::Vector2d& q) const { return R_.transpose() * (q / s_ - t_); }
  const Eigen::Matrix2d& rotation() const { return R_; }
  const Eigen::Vector2d& translation() const { return t_; }
  double scale() const { return s_; }

 private:
  Eigen::Matrix2d R_;
  Eigen::Vector2d t_;
  double s_;
};

}  // namespace tbv
