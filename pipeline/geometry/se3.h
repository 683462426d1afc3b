#pragma once
// Rigid transforms in the AV2 naming: a_SE3_b maps coordinates in frame b to frame a,
// p_a = R * p_b + t. Quaternions are read in the file order (qw, qx, qy, qz), Hamilton,
// and normalised on construction (a zero or non-finite quaternion is an input error).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>

namespace tbv {

class SE3 {
 public:
  SE3() : R_(Eigen::Matrix3d::Identity()), t_(Eigen::Vector3d::Zero()) {}
  SE3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) : R_(R), t_(t) {}

  /// From the AV2 columns. Throws tbv::Error(where, ...) for a NaN or (near) zero-norm quaternion.
  static SE3 from_quaternion(double qw, double qx, double qy, double qz, double tx, double ty, double tz,
                             const std::string& where = {});

  const Eigen::Matrix3d& rotation() const { return R_; }
  const Eigen::Vector3d& translation() const { return t_; }
  Eigen::Quaterniond quaternion() const { return Eigen::Quaterniond(R_); }

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return R_ * p + t_; }
  /// Composition: (a_SE3_b * b_SE3_c) = a_SE3_c.
  SE3 operator*(const SE3& other) const { return SE3(R_ * other.R_, R_ * other.t_ + t_); }
  SE3 inverse() const { return SE3(R_.transpose(), -(R_.transpose() * t_)); }

  /// Rotation of a direction (no translation).
  Eigen::Vector3d rotate(const Eigen::Vector3d& d) const { return R_ * d; }
  /// Heading of the x axis in the parent frame, radians, counter-clockwise from parent +x.
  double yaw() const;

 private:
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
};

}  // namespace tbv
