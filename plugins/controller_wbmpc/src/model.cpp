#include "amflow/wbmpc/model.hpp"

#include <cmath>

namespace amflow::wbmpc {

DiscreteModel DiscreteModel::exact(const ModelParameters& params, double dt) {
  DiscreteModel m;
  m.A.setIdentity();
  m.B.setZero();
  for (int i = 0; i < 3; ++i) {
    // Translational double integrator: p+ = p + dt v + dt^2/(2m) f, v+ = v + dt/m f.
    m.A(kIdxP + i, kIdxV + i) = dt;
    m.B(kIdxP + i, kIdxF + i) = 0.5 * dt * dt / params.mass;
    m.B(kIdxV + i, kIdxF + i) = dt / params.mass;
    // Rotational double integrator (small-angle eta' = omega).
    const double inv_inertia = 1.0 / params.inertia(i);
    m.A(kIdxEta + i, kIdxOmega + i) = dt;
    m.B(kIdxEta + i, kIdxTau + i) = 0.5 * dt * dt * inv_inertia;
    m.B(kIdxOmega + i, kIdxTau + i) = dt * inv_inertia;
  }
  // First-order lag q' = k_q (q_ref - q): q+ = e^{-k dt} q + (1 - e^{-k dt}) q_ref.
  const double a = std::exp(-params.k_q * dt);
  for (int j = 0; j < kNq; ++j) {
    m.A(kIdxQ + j, kIdxQ + j) = a;
    m.B(kIdxQ + j, kIdxQref + j) = 1.0 - a;
  }
  return m;
}

StateVector continuous_dynamics(const ModelParameters& params, const StateVector& x,
                                const ControlVector& u) {
  StateVector xd;
  xd.segment<3>(kIdxP) = x.segment<3>(kIdxV);
  xd.segment<3>(kIdxV) = u.segment<3>(kIdxF) / params.mass;
  xd.segment<3>(kIdxEta) = x.segment<3>(kIdxOmega);
  xd.segment<3>(kIdxOmega) = u.segment<3>(kIdxTau).cwiseQuotient(params.inertia);
  xd.segment<kNq>(kIdxQ) = params.k_q * (u.segment<kNq>(kIdxQref) - x.segment<kNq>(kIdxQ));
  return xd;
}

}  // namespace amflow::wbmpc
