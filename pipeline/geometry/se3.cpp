#include "geometry/se3.h"

#include <cmath>

#include "core/error.h"

namespace tbv {

SE3 SE3::from_quaternion(double qw, double qx, double qy, double qz, double tx, double ty, double tz,
                         const std::string& where) {
  const double norm = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  TBV_CHECK(std::isfinite(norm) && std::isfinite(tx) && std::isfinite(ty) && std::isfinite(tz), where,
            "pose has a non-finite value (q = [{}, {}, {}, {}], t = [{}, {}, {}])", qw, qx, qy, qz, tx, ty,
            tz);
  // A unit quaternion written as doubles has norm 1 to ~1e-16; anything far off is not a rotation.
  TBV_CHECK(norm > 1e-6, where, "quaternion has zero norm");
  const Eigen::Quaterniond q(qw / norm, qx / norm, qy / norm, qz / norm);
  return SE3(q.toRotationMatrix(), Eigen::Vector3d(tx, ty, tz));
}

double SE3::yaw() const {
  return std::atan2(R_(1, 0), R_(0, 0));
}

}  // namespace tbv
