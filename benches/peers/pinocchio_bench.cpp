// Pinocchio (C++, from the `pin` wheel's headers and libraries) timed on
// the same URDF and the same kind of states as `sffr bench dynamics`:
// CRBA, RNEA bias (nonLinearEffects), ABA, and an RK4 step at 1 ms built
// from four ABAs and Lie-group integration (Pinocchio has no integrator).
// Same method as ours: batches of 100 calls over 64 random states, median
// (and min) of the batch means. Prints one JSON object (µs per call).
//
// Built and run by benches/peers/peers.py; not part of the Rust build.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

using namespace pinocchio;

template <class F>
static void timeit(const char* name, int calls, F f, bool last) {
  const int batch = 100;
  for (int i = 0; i < std::max(calls / 20, batch); ++i) f();
  std::vector<double> per;
  for (int b = 0; b < std::max(calls / batch, 1); ++b) {
    auto t = std::chrono::steady_clock::now();
    for (int i = 0; i < batch; ++i) f();
    per.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t).count() / batch);
  }
  std::sort(per.begin(), per.end());
  std::printf("  \"%s\": {\"p50_us\": %.5f, \"min_us\": %.5f}%s\n", name, per[per.size() / 2], per[0], last ? "" : ",");
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: pinocchio_bench ROBOT.urdf CALLS\n");
    return 2;
  }
  Model model;
  pinocchio::urdf::buildModel(argv[1], JointModelFreeFlyer(), model);
  model.gravity.setZero();
  Data data(model);
  const int calls = std::atoi(argv[2]);
  std::mt19937_64 rng(0x9E3779B97F4A7C15ull);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 64;
  std::vector<Eigen::VectorXd> qs, vs, ts;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd q(model.nq), v(model.nv), t(model.nv);
    for (int k = 0; k < model.nq; ++k) q[k] = u(rng);
    q.segment<4>(3).normalize();
    for (int k = 0; k < model.nv; ++k) v[k] = 0.5 * u(rng), t[k] = u(rng);
    qs.push_back(q), vs.push_back(v), ts.push_back(t);
  }
  int i = 0;
  auto next = [&] { return i = (i + 1) % n; };
  volatile double sink = 0;
  std::printf("{\n  \"nq\": %d, \"nv\": %d,\n", model.nq, model.nv);
  timeit("mass_matrix_crba", calls, [&] { int k = next(); crba(model, data, qs[k]); sink = data.M(0, 0); }, false);
  timeit("bias_rnea", calls, [&] { int k = next(); nonLinearEffects(model, data, qs[k], vs[k]); sink = data.nle[0]; }, false);
  timeit("forward_dynamics_aba", calls, [&] { int k = next(); aba(model, data, qs[k], vs[k], ts[k]); sink = data.ddq[0]; }, false);
  Eigen::VectorXd q(model.nq), v(model.nv), qt(model.nq), vt(model.nv), k1(model.nv), k2(model.nv), k3(model.nv), k4(model.nv),
      a1(model.nv), a2(model.nv), a3(model.nv), a4(model.nv), dq(model.nv);
  const double h = 1e-3;
  timeit("rk4_step", calls / 4, [&] {
    int k = next();
    q = qs[k], v = vs[k];
    const Eigen::VectorXd& tau = ts[k];
    a1 = aba(model, data, q, v, tau); k1 = v;
    integrate(model, q, k1 * (h / 2), qt); vt = v + a1 * (h / 2);
    a2 = aba(model, data, qt, vt, tau); k2 = vt;
    integrate(model, q, k2 * (h / 2), qt); vt = v + a2 * (h / 2);
    a3 = aba(model, data, qt, vt, tau); k3 = vt;
    integrate(model, q, k3 * h, qt); vt = v + a3 * h;
    a4 = aba(model, data, qt, vt, tau); k4 = vt;
    dq = (k1 + 2 * k2 + 2 * k3 + k4) * (h / 6);
    integrate(model, q, dq, qt);
    v += (a1 + 2 * a2 + 2 * a3 + a4) * (h / 6);
    sink = qt[0] + v[0];
  }, true);
  std::printf("}\n");
  return 0;
}
