#include "envs/acrobot.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace chdqn {
namespace {

// numpy's float32 trig kernel, one lane. Every `std::fma` here is a fused multiply-add in numpy
// too (npyv_muladd_f32 on FMA3/AVX512 targets).
float numpy_sincosf(float x, bool cosine) {
  if (std::isnan(x)) return x;
  const float max_cody = cosine ? 71476.0625F : 117435.992F;
  if (!(std::fabs(x) <= max_cody)) return cosine ? std::cos(x) : std::sin(x);  // libm fallback

  const float two_over_pi = 0x1.45f306p-1F;
  const float rint_magic = 0x1.800000p+23F;
  float quadrant = x * two_over_pi;
  quadrant = (quadrant + rint_magic) - rint_magic;  // round to nearest even

  float r = std::fma(quadrant, -0x1.921fb0p+00F, x);  // Cody-Waite: x - q * pi/2, in 3 parts
  r = std::fma(quadrant, -0x1.5110b4p-22F, r);
  r = std::fma(quadrant, -0x1.846988p-48F, r);
  const float r2 = r * r;

  float c = std::fma(0x1.98e616p-16F, r2, -0x1.6c06dcp-10F);
  c = std::fma(c, r2, 0x1.55553cp-05F);
  c = std::fma(c, r2, -0x1.000000p-01F);
  c = std::fma(c, r2, 0x1.000000p+00F);

  float s = std::fma(0x1.7d3bbcp-19F, r2, -0x1.a06bbap-13F);
  s = std::fma(s, r2, 0x1.11119ap-07F);
  s = std::fma(s, r2, -0x1.555556p-03F);
  s = s * r2;
  s = std::fma(s, r, r);

  auto iq = static_cast<std::int32_t>(std::nearbyint(quadrant));
  if (cosine) iq += 1;
  float out = (iq & 1) == 0 ? s : c;
  if ((iq & 2) == 2) out = 0.0F - out;
  return out;
}

bool is_float32(double v) { return static_cast<double>(static_cast<float>(v)) == v; }

}  // namespace

float numpy_sinf(float x) { return numpy_sincosf(x, false); }
float numpy_cosf(float x) { return numpy_sincosf(x, true); }

Acrobot::Obs Acrobot::reset(Rng& rng) {
  for (double& v : state_) v = static_cast<float>(rng.uniform(kResetLow, kResetHigh));
  float32_state_ = true;
  clock_.restart();
  return observation();
}

void Acrobot::set_state(const State& state, int elapsed_steps) {
  check_finite_state(kSpec.id, state);
  state_ = state;
  float32_state_ = elapsed_steps == 0 && std::all_of(state.begin(), state.end(), is_float32);
  clock_.restart(elapsed_steps);
}

Acrobot::Obs Acrobot::observation() const {
  const auto& s = state_;
  if (float32_state_) {
    const auto t1 = static_cast<float>(s[0]);
    const auto t2 = static_cast<float>(s[1]);
    return {numpy_cosf(t1), numpy_sinf(t1),           numpy_cosf(t2),
            numpy_sinf(t2), static_cast<float>(s[2]), static_cast<float>(s[3])};
  }
  return {static_cast<float>(std::cos(s[0])), static_cast<float>(std::sin(s[0])),
          static_cast<float>(std::cos(s[1])), static_cast<float>(std::sin(s[1])),
          static_cast<float>(s[2]),           static_cast<float>(s[3])};
}

double Acrobot::height() const { return -std::cos(state_[0]) - std::cos(state_[1] + state_[0]); }

namespace {

using Aug = std::array<double, 5>;  // theta1, theta2, dtheta1, dtheta2, torque

// acrobot.py `_dsdt`, book dynamics, in the source's evaluation order.
Aug dsdt(const Aug& y) {
  constexpr double m1 = Acrobot::kLinkMass1;
  constexpr double m2 = Acrobot::kLinkMass2;
  constexpr double l1 = Acrobot::kLinkLength1;
  constexpr double lc1 = Acrobot::kLinkComPos1;
  constexpr double lc2 = Acrobot::kLinkComPos2;
  constexpr double I1 = Acrobot::kLinkMoi;
  constexpr double I2 = Acrobot::kLinkMoi;
  constexpr double g = Acrobot::kGravity;
  constexpr double pi = Acrobot::kPi;
  const double a = y[4];
  const double theta1 = y[0];
  const double theta2 = y[1];
  const double dtheta1 = y[2];
  const double dtheta2 = y[3];

  const double d1 =
      m1 * python_square(lc1) +
      m2 * (python_square(l1) + python_square(lc2) + 2 * l1 * lc2 * std::cos(theta2)) + I1 + I2;
  const double d2 = m2 * (python_square(lc2) + l1 * lc2 * std::cos(theta2)) + I2;
  const double phi2 = m2 * lc2 * g * std::cos(theta1 + theta2 - pi / 2.0);
  const double phi1 = -m2 * l1 * lc2 * python_square(dtheta2) * std::sin(theta2) -
                      2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * std::sin(theta2) +
                      (m1 * lc1 + m2 * l1) * g * std::cos(theta1 - pi / 2) + phi2;
  const double ddtheta2 =
      (a + d2 / d1 * phi1 - m2 * l1 * lc2 * python_square(dtheta1) * std::sin(theta2) - phi2) /
      (m2 * python_square(lc2) + I2 - python_square(d2) / d1);
  const double ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
  return {dtheta1, dtheta2, ddtheta1, ddtheta2, 0.0};
}

Aug axpy(const Aug& y, double h, const Aug& k) {  // y + h * k, as numpy computes it
  Aug out;
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = y[i] + h * k[i];
  return out;
}

double wrap(double x, double m, double M) {  // acrobot.py `wrap`: loops, not fmod
  const double diff = M - m;
  while (x > M) x = x - diff;
  while (x < m) x = x + diff;
  return x;
}

double bound(double x, double m, double M) {  // Python min(max(x, m), M)
  const double lo = m > x ? m : x;
  return M < lo ? M : lo;
}

}  // namespace

StepResult<6> Acrobot::step(int action) {
  if (action < 0 || action >= kSpec.num_actions) {
    throw_bad_action(kSpec.id, action, kSpec.num_actions);
  }
  clock_.check_can_step(kSpec.id);

  // acrobot.py `rk4(self._dsdt, s_augmented, [0, dt])`: one classic RK4 step.
  const Aug y0 = {state_[0], state_[1], state_[2], state_[3], kAvailTorque[action]};
  const double dt = kDt - 0;
  const double dt2 = dt / 2.0;
  const Aug k1 = dsdt(y0);
  const Aug k2 = dsdt(axpy(y0, dt2, k1));
  const Aug k3 = dsdt(axpy(y0, dt2, k2));
  const Aug k4 = dsdt(axpy(y0, dt, k3));
  const double h = dt / 6.0;
  State ns;
  for (std::size_t i = 0; i < ns.size(); ++i) {
    ns[i] = y0[i] + h * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
  ns[0] = wrap(ns[0], -kPi, kPi);
  ns[1] = wrap(ns[1], -kPi, kPi);
  ns[2] = bound(ns[2], -kMaxVel1, kMaxVel1);
  ns[3] = bound(ns[3], -kMaxVel2, kMaxVel2);
  check_finite_state(kSpec.id, ns);
  state_ = ns;
  float32_state_ = false;

  const bool terminated = -std::cos(state_[0]) - std::cos(state_[1] + state_[0]) > 1.0;
  const bool truncated = clock_.tick(terminated, kSpec.max_episode_steps);
  return {observation(), terminated ? 0.0 : -1.0, terminated, truncated};
}

}  // namespace chdqn
