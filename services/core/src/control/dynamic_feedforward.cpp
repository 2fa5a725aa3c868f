#include "cdpr/control/dynamic_feedforward.hpp"

#include <Eigen/Cholesky>

namespace cdpr {

bool pseudo_inverse_tensions(const WrenchMatrix& W, const Wrench& w, CableVector& t) {
  const Mat6 WWt = W * W.transpose();
  const Eigen::LLT<Mat6> llt(WWt);
  if (llt.info() != Eigen::Success) {
    t.setZero();
    return false;
  }
  t.noalias() = W.transpose() * llt.solve(w);
  return true;
}

}  // namespace cdpr
