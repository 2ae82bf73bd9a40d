// Particle-filter localization on an occupancy grid (MRPT), amcl-compatible parameters.
#include "composite_nav/localizer.h"

#include <mrpt/bayes/CParticleFilter.h>
#include <mrpt/core/round.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/math/distributions.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/slam/CMonteCarloLocalization2D.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <set>
#include <stdexcept>

#include "composite_nav/angles.h"
#include "composite_nav/params/table.h"

namespace composite_nav {

const char* toString(LocalizerState s) {
  switch (s) {
    case LocalizerState::Uninitialized: return "uninitialized";
    case LocalizerState::Initializing: return "initializing";
    case LocalizerState::Tracking: return "tracking";
    case LocalizerState::Lost: return "lost";
  }
  return "?";
}

// ----------------------------------------------------------------------------- params
namespace {
void req(bool ok, const char* field, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string("LocalizerParams.") + field + ": " + what);
}
bool fin(double v) { return std::isfinite(v); }
// A value in a message: %g keeps 1e300 short (std::to_string prints all 301 digits).
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

void LocalizerParams::validate() const {
  // Each field within its table range (localizer.def), then the relations between fields.
  params::checkRanges(*this, "LocalizerParams");
  req(max_particles >= min_particles, "max_particles", "must be >= min_particles");
  req(recovery_alpha_slow == 0.0 || recovery_alpha_fast > recovery_alpha_slow, "recovery_alpha_fast",
      "must be > recovery_alpha_slow when recovery is enabled");
  req(lost_xy_std > converged_xy_std, "lost_xy_std", "must be > converged_xy_std");
}

bool LocalizerParams::needsReinit(const LocalizerParams& a, const LocalizerParams& b) {
  return a.kld_adaptive != b.kld_adaptive || a.max_particles != b.max_particles;
}

// ----------------------------------------------------------------------------- motion
namespace {
// amcl's "diff" model (rot1, trans, rot2 with variances alpha * motion^2; the rotation
// noise of a reverse move uses the angle to the nearer of 0 / pi, as amcl does), linearised
// into a Gaussian on the increment (x, y, phi) in the previous robot frame. MRPT draws one
// sample of it per particle. A floor of 1 mm / 0.05 deg keeps the set from collapsing when
// the robot creeps.
mrpt::math::CMatrixDouble33 odometryCovariance(const Pose2& d, const LocalizerParams& P) {
  const double t = std::hypot(d.x, d.y);
  const double r1 = t < 0.01 ? 0.0 : std::atan2(d.y, d.x);
  const double r2 = wrapAngle(d.yaw - r1);
  auto nearer = [](double a) { return std::min(std::abs(wrapAngle(a)), std::abs(wrapAngle(a - M_PI))); };
  const double r1n = nearer(r1), r2n = nearer(r2);
  const double v_r1 = P.odom_alpha1 * r1n * r1n + P.odom_alpha2 * t * t;
  const double v_t = P.odom_alpha3 * t * t + P.odom_alpha4 * (r1n * r1n + r2n * r2n);
  const double v_r2 = P.odom_alpha1 * r2n * r2n + P.odom_alpha2 * t * t;
  Eigen::Matrix3d J;  // d(x, y, phi) / d(r1, t, r2)
  J << -t * std::sin(r1), std::cos(r1), 0.0, t * std::cos(r1), std::sin(r1), 0.0, 1.0, 0.0, 1.0;
  const Eigen::Matrix3d C = J * Eigen::Vector3d(v_r1, v_t, v_r2).asDiagonal() * J.transpose();
  mrpt::math::CMatrixDouble33 out;
  const double floor_xy = 1e-6, floor_a = std::pow(0.05 * M_PI / 180.0, 2);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = C(r, c) + (r == c ? (r < 2 ? floor_xy : floor_a) : 0.0);
  return out;
}

// The Localizer's own random numbers. MRPT's particle filter (CParticleFilter::executeOn,
// CPoseRandomSampler, CParticleFilterCapable::fastDrawSample / computeResampling) draws
// from mrpt::random::getRandomGenerator(), one generator per process whose cached second
// Gaussian survives randomize(): two Localizers (or one re-seeded) would share, and depend
// on, everything else that draws from it. Every draw of a Localizer comes from here.
struct RandomSource {
  std::mt19937 eng{std::random_device{}()};  // seed 0 (LocalizerParams) keeps this
  std::normal_distribution<double> gauss{0.0, 1.0};
  void seed(uint32_t s) {
    eng.seed(s);
    gauss.reset();  // drop a cached second sample
  }
  double normal() { return gauss(eng); }
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(eng); }
};

}  // namespace

bool covarianceSqrt(const Eigen::Matrix3d& cov, Eigen::Matrix3d* Z, std::string* why) {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (!fin(cov(r, c)))
        return fail("covariance entry (" + std::to_string(r) + ", " + std::to_string(c) + ") = " + num(cov(r, c)) +
                    " is not finite");
  mrpt::math::CMatrixDouble33 C, V;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) C(r, c) = cov(r, c);
  std::vector<double> ev;
  bool ok = false;
  try {
    ok = C.eig_symmetric(V, ev);
  } catch (const std::exception& e) {
    return fail(std::string("symmetric eigen-decomposition threw: ") + e.what());
  }
  // MRPT leaves the vectors empty (or short) when the solver does not converge.
  if (!ok || ev.size() != 3)
    return fail("symmetric eigen-decomposition failed (" + std::to_string(ev.size()) + " eigenvalues)");
  Eigen::Matrix3d out;
  for (int c = 0; c < 3; ++c) {
    if (!fin(ev[c]) || ev[c] < 0.0) return fail("eigenvalue " + std::to_string(c) + " = " + num(ev[c]));
    const double sq = std::sqrt(ev[c]);
    for (int r = 0; r < 3; ++r) {
      out(r, c) = V(r, c) * sq;
      if (!fin(out(r, c))) return fail("square-root factor is not finite");
    }
  }
  *Z = out;
  return true;
}

namespace {
// SE(2) exponential / logarithm: (vx, vy, w) <-> the pose reached by moving on a circular arc
// (constant velocity twist) for unit time. Used to cut an increment into equal sub-steps.
Pose2 se2Exp(double vx, double vy, double w) {
  const double a = std::abs(w) < 1e-9 ? 1.0 - w * w / 6.0 : std::sin(w) / w;
  const double b = std::abs(w) < 1e-9 ? w / 2.0 : (1.0 - std::cos(w)) / w;
  return {a * vx - b * vy, b * vx + a * vy, w};
}
void se2Log(const Pose2& p, double* vx, double* vy, double* w) {
  *w = wrapAngle(p.yaw);
  const double a = std::abs(*w) < 1e-9 ? 1.0 - *w * *w / 6.0 : std::sin(*w) / *w;
  const double b = std::abs(*w) < 1e-9 ? *w / 2.0 : (1.0 - std::cos(*w)) / *w;
  const double det = a * a + b * b;  // > 0 for |w| < 2 pi
  *vx = (a * p.x + b * p.y) / det;
  *vy = (-b * p.x + a * p.y) / det;
}
}  // namespace

MotionSplit splitIncrement(const Pose2& incr, double max_d, double max_a) {
  double vx, vy, w;
  se2Log(incr, &vx, &vy, &w);
  // The arc length bounds each sub-step's chord: arc / n <= max_d.
  const double t = std::hypot(vx, vy), a = std::abs(w);
  int n = 1;
  if (max_d > 0.0 && t > max_d) n = std::max(n, static_cast<int>(std::ceil(t / max_d)));
  if (max_a > 0.0 && a > max_a) n = std::max(n, static_cast<int>(std::ceil(a / max_a)));
  n = std::min(n, kMaxMotionSteps);
  MotionSplit out;
  out.steps = n;
  if (n == 1) {
    out.step = incr;
    return out;
  }
  out.step = se2Exp(vx / n, vy / n, w / n);
  return out;
}

namespace {
// CPoseRandomSampler for a CPosePDFGaussian (MRPT 2.5 CPoseRandomSampler.cpp), drawing from
// a RandomSource: mean + V sqrt(D) n, n ~ N(0, I_3), cov = V D V^T, phi wrapped. set() is
// checked: false (and why) when the covariance cannot be factored; the sampler is then unusable.
class GaussianPoseSampler {
 public:
  bool set(const Pose2& mean, const mrpt::math::CMatrixDouble33& cov, std::string* why) {
    mean_ = mean;
    Eigen::Matrix3d C, Z;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) C(r, c) = cov(r, c);
    if (!fin(mean.x) || !fin(mean.y) || !fin(mean.yaw)) {
      *why = "motion mean is not finite";
      return false;
    }
    if (!covarianceSqrt(C, &Z, why)) return false;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Z_(r, c) = Z(r, c);
    return true;
  }
  // An increment of `steps` sub-steps (splitIncrement): each drawn from this Gaussian, composed.
  void setSteps(int steps) { steps_ = std::max(1, steps); }
  mrpt::poses::CPose3D draw(RandomSource& rng) const {
    if (steps_ == 1) {
      const Pose2 p = drawOne(rng);
      return mrpt::poses::CPose3D(p.x, p.y, 0.0, p.yaw, 0.0, 0.0);
    }
    Pose2 acc{0.0, 0.0, 0.0};
    for (int k = 0; k < steps_; ++k) acc = compose(acc, drawOne(rng));
    return mrpt::poses::CPose3D(acc.x, acc.y, 0.0, wrapAngle(acc.yaw), 0.0, 0.0);
  }

 private:
  Pose2 drawOne(RandomSource& rng) const {
    double v[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < 3; ++i) {
      const double n = rng.normal();
      for (int d = 0; d < 3; ++d) v[d] += Z_(d, i) * n;
    }
    mrpt::poses::CPose2D p(mean_.x + v[0], mean_.y + v[1], mean_.yaw + v[2]);
    p.normalizePhi();
    return {p.x(), p.y(), p.phi()};
  }
  int steps_ = 1;
  Pose2 mean_;
  mrpt::math::CMatrixDouble33 Z_;
};
}  // namespace

// ----------------------------------------------------------------------------- filter
// The MRPT particle set with the observation likelihood replaced by amcl's likelihood field
// on our precomputed distance transform: an O(1) table lookup per beam, no lazy cache fill,
// and laser_likelihood_max_dist costs nothing (MRPT's own field searches a window of that
// radius per cell). Particles live in the grid frame G.
class Localizer::Filter : public mrpt::slam::CMonteCarloLocalization2D {
 public:
  using CMonteCarloLocalization2D::CMonteCarloLocalization2D;

  // Set before each executeOn().
  const std::vector<float>* table = nullptr;  // log-likelihood per cell
  const int8_t* cells = nullptr;               // occupancy (a robot cannot stand in an obstacle)
  float outside = 0.f;                         // table value off the grid
  // false: `table` holds log p per cell and the scan log-likelihood is their sum (the product
  // of the beams); true: it holds p^3 and the scan weight is 1 + sum of p^3 (amcl's
  // likelihood_field), returned as its log.
  bool cube_sum = false;
  int W = 0, H = 0;
  double inv_res = 1.0;
  const double* ex = nullptr;
  const double* ey = nullptr;
  size_t nb = 0;
  // Accumulated over one update: sum of w_prev * exp(loglik / nb), sum of w_prev.
  mutable double acc_wl = 0.0, acc_w = 0.0;

  double logLik(double px, double py, double yaw) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    double ll = 0.0;
    const float* T = table->data();
    // A pose inside an obstacle scores below any free pose: as if no beam matched, times
    // 1e-9. Without it a particle inside a solid block (a cage row rasterised full) sees
    // every end point at distance 0 and wins.
    {
      const double cx = px * inv_res, cy = py * inv_res;
      if (cx >= 0 && cy >= 0 && cx < W && cy < H && cells[static_cast<size_t>(cy) * W + static_cast<size_t>(cx)] >= 50)
        return (cube_sum ? std::log1p(static_cast<double>(nb) * outside) : static_cast<double>(nb) * outside) - 20.7;
    }
    for (size_t k = 0; k < nb; ++k) {
      const double gx = (px + c * ex[k] - s * ey[k]) * inv_res;
      const double gy = (py + s * ex[k] + c * ey[k]) * inv_res;
      // Casting after the range test keeps negative fractions off cell 0.
      if (gx >= 0 && gy >= 0 && gx < W && gy < H)
        ll += T[static_cast<size_t>(gy) * W + static_cast<size_t>(gx)];
      else
        ll += outside;
    }
    return cube_sum ? std::log1p(ll) : ll;
  }

  // Scan log-likelihood of particle i at (px, py, yaw); accumulates the recovery averages.
  double weigh(size_t i, double px, double py, double yaw) const {
    const double ll = logLik(px, py, yaw);
    accumulate(i, ll);
    return ll;
  }

  // Adds particle i, of scan log-likelihood ll, to the recovery averages.
  void accumulate(size_t i, double ll) const {
    const double w = std::exp(m_particles[i].log_w);  // previous weight (normalised: max 1)
    // Mean per-beam likelihood (cube_sum: mean per-beam p^3), the scale of w_slow / w_fast.
    const double nbd = static_cast<double>(std::max<size_t>(1, nb));
    acc_wl += w * (cube_sum ? std::expm1(ll) / nbd : std::exp(ll / nbd));
    acc_w += w;
  }

  // Progressive correction of a degenerate update (see step()); set per update.
  double temper_ess = 0.0;  // trigger: ESS fraction of the one-shot update below this; 0: off
  int temper_max_stages = 0;
  mutable int temper_stages = 0;  // stages run on the last step()

  double PF_SLAM_computeObservationLikelihoodForParticle(
      const mrpt::bayes::CParticleFilter::TParticleFilterOptions& /*opts*/, const size_t i,
      const mrpt::obs::CSensoryFrame& /*sf*/, const mrpt::poses::CPose3D& x) const override {
    return weigh(i, x.x(), x.y(), x.yaw());
  }

  // One filter update: what mrpt::bayes::CParticleFilter::executeOn() does for
  // pfStandardProposal with prMultinomial resampling (MRPT 2.5: CParticleFilter.cpp,
  // PF_implementations.h PF_SLAM_implementation_pfStandardProposal,
  // CParticleFilterCapable.cpp prepareFastDrawSample / fastDrawSample / computeResampling,
  // CPoseRandomSampler.cpp), step for step, except that every random number comes from
  // `rng` instead of MRPT's process-global generator (none of those MRPT functions takes a
  // generator). `motion`: the odometry increment's Gaussian (mean in the previous robot
  // frame); null: weight only. Returns the ESS before resampling.
  double step(const GaussianPoseSampler* motion, const mrpt::bayes::CParticleFilter::TParticleFilterOptions& o,
              RandomSource& rng, bool low_variance) {
    if (o.PF_algorithm != mrpt::bayes::CParticleFilter::pfStandardProposal ||
        o.resamplingMethod != mrpt::bayes::CParticleFilter::prMultinomial)
      throw std::logic_error("Localizer::Filter::step implements pfStandardProposal + prMultinomial only");
    if (m_particles.empty()) throw std::logic_error("Localizer::Filter::step: no particles");
    // 1) Prediction: draw each particle's increment from the motion model.
    if (motion) {
      if (!o.adaptiveSampleSize) {
        for (auto& part : m_particles) {
          const mrpt::poses::CPose3D incr = motion->draw(rng);
          const mrpt::poses::CPose3D fin = mrpt::poses::CPose3D(mrpt::math::TPose3D(part.d)) + incr;
          part.d = mrpt::math::TPose2D(fin.asTPose());
        }
      } else {
        predictKld(*motion, rng, low_variance);
      }
    }
    // 2) Update: weight by the scan likelihood (tempered by powFactor).
    std::vector<double> ll(m_particles.size());
    for (size_t i = 0; i < m_particles.size(); ++i) {
      const auto& d = m_particles[i].d;
      ll[i] = weigh(i, d.x, d.y, d.phi);
      if (!std::isfinite(ll[i])) throw std::runtime_error("non-finite scan log-likelihood");
    }
    temper_stages = 0;
    if (temper_ess > 0.0 && temper_max_stages > 0 && essAfter(ll, o.powFactor) < temper_ess)
      temper(ll, o.powFactor, rng);
    for (size_t i = 0; i < m_particles.size(); ++i) m_particles[i].log_w += ll[i] * o.powFactor;
    // 3) Normalise, 4) resample (fixed sample size only: KLD resamples in the prediction).
    normalizeWeights();
    const double ess = ESS();
    if (!o.adaptiveSampleSize && ess < o.BETA) {
      if (low_variance)
        resampleSystematic(rng);
      else
        resampleMultinomial(rng);
    }
    return ess;
  }

 private:
  // ESS fraction (sum w)^2 / (N sum w^2) of the weights exp(log_w + delta ll), the set untouched.
  double essAfter(const std::vector<double>& ll, double delta) const {
    const size_t M = m_particles.size();
    double mx = -std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < M; ++i) mx = std::max(mx, m_particles[i].log_w + delta * ll[i]);
    double s1 = 0.0, s2 = 0.0;
    for (size_t i = 0; i < M; ++i) {
      const double w = std::exp(m_particles[i].log_w + delta * ll[i] - mx);
      s1 += w;
      s2 += w * w;
    }
    return s2 > 0.0 ? s1 * s1 / (static_cast<double>(M) * s2) : 0.0;
  }

  // Progressive correction (Oudjane and Musso; adaptive tempering in sequential Monte Carlo):
  // when the prediction is much wider than the scan likelihood (a large odometry increment
  // under a motion noise that grows with it), a one-shot update leaves a handful of particles
  // carrying all the weight, wherever the cloud happened to put them, not where the
  // likelihood peaks. Instead the likelihood is applied in pieces: the largest exponent
  // that keeps half of the set effective, then systematic resampling and a regularisation
  // jitter (Gaussian kernel with the cloud's covariance times Silverman's bandwidth factor
  // for 3 dimensions, so the copies explore around the survivors), then the next piece on
  // the moved particles, until the rest of the exponent can be applied at once or
  // temper_max_stages is reached. On return ll holds the final particles' log-likelihoods
  // scaled so that the caller's log_w += ll * full applies exactly the part of the exponent
  // the stages did not use. The recovery averages are recomputed on the final set: the
  // local search is what the scan is compared with, so random particles are injected only
  // when it found no fit (locally before globally).
  void temper(std::vector<double>& ll, double full, RandomSource& rng) {
    const size_t M = m_particles.size();
    constexpr double kStageEss = 0.5;
    const double h = std::pow(4.0 / 5.0, 1.0 / 7.0) * std::pow(static_cast<double>(M), -1.0 / 7.0);
    double left = full;
    while (temper_stages < temper_max_stages && essAfter(ll, left) < kStageEss) {
      // Largest delta in (0, left) with ESS >= kStageEss (ESS falls as delta grows).
      double lo = 0.0, hi = left;
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        (essAfter(ll, mid) >= kStageEss ? lo : hi) = mid;
      }
      const double delta = std::max(lo, 1e-6 * full);
      for (size_t i = 0; i < M; ++i) m_particles[i].log_w += delta * ll[i];
      left -= delta;
      resampleSystematic(rng);
      // Kernel: the resampled cloud's covariance (yaw about its circular mean).
      double mx = 0.0, my = 0.0, sc = 0.0, ss = 0.0;
      for (const auto& p : m_particles) {
        mx += p.d.x;
        my += p.d.y;
        sc += std::cos(p.d.phi);
        ss += std::sin(p.d.phi);
      }
      mx /= M;
      my /= M;
      const double ma = std::atan2(ss, sc);
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (const auto& p : m_particles) {
        const Eigen::Vector3d v(p.d.x - mx, p.d.y - my, wrapAngle(p.d.phi - ma));
        C += v * v.transpose();
      }
      C /= static_cast<double>(M);
      Eigen::Matrix3d Z;
      std::string why;
      if (!covarianceSqrt(C, &Z, &why)) throw std::runtime_error("tempering kernel: " + why);
      Z *= h;
      for (size_t i = 0; i < M; ++i) {
        auto& d = m_particles[i].d;
        const Eigen::Vector3d n(rng.normal(), rng.normal(), rng.normal());
        const Eigen::Vector3d j = Z * n;
        d.x += j(0);
        d.y += j(1);
        d.phi = wrapAngle(d.phi + j(2));
        ll[i] = logLik(d.x, d.y, d.phi);
        if (!std::isfinite(ll[i])) throw std::runtime_error("non-finite scan log-likelihood");
      }
      ++temper_stages;
    }
    if (temper_stages == 0) return;
    acc_wl = acc_w = 0.0;
    for (size_t i = 0; i < M; ++i) accumulate(i, ll[i]);
    for (auto& v : ll) v *= left / full;
  }

  // Dieter Fox's KLD sampling as PF_SLAM_implementation_pfStandardProposal does it: draw
  // parents by weight (MRPT's 20-bin lookup table of fastDrawSample), move each by a motion
  // sample, grow the set until it covers the occupied (x, y, phi) bins to KLD_epsilon.
  //
  // low_variance: the sample size is found that way (the same draws decide the KLD bins), but
  // the parents of the new set are then chosen by systematic resampling, one uniform for all
  // (Thrun et al., Probabilistic Robotics, table 4.4), each paired with one of the motion
  // samples already drawn. Multinomial parents add a random walk to the cloud's mean in every
  // direction the scan does not observe (along an aisle), about s / sqrt(N) per update for a
  // spread s; systematic resampling keeps each particle's number of copies within one of N w_i.
  // Measured on the scenario bags (doc/LOCALIZER.md, "Against amcl"): it matters with the flat
  // weights of laser_cube_sum (along-track RMSE about halved), not with the product.
  void predictKld(const GaussianPoseSampler& motion, RandomSource& rng, bool low_variance) {
    const auto& k = options.KLD_params;
    const size_t M = m_particles.size();
    // prepareFastDrawSample (adaptive case), default evaluator = the log weight.
    constexpr size_t kBins = 20;
    const std::vector<double> pdf = normalisedWeights();
    std::array<double, kBins + 1> thr{};
    std::array<size_t, kBins> thr_idx{};
    for (size_t j = 0; j < kBins; ++j) thr[j] = static_cast<double>(j) / static_cast<double>(kBins);
    thr[kBins] = 1.0;
    {
      double cdf = 0.0;
      size_t j = 0;
      for (size_t i = 0; i < M && j < kBins; ++i) {
        double next = cdf + pdf[i];
        if (i == M - 1 || next > 1.0) next = 1.0;
        while (j < kBins && thr[j] < next) thr_idx[j++] = i;
        cdf = next;
      }
    }
    auto drawParent = [&]() {
      const double u = rng.uniform(0.0, 0.999999);
      const size_t j = static_cast<size_t>(std::floor(u * (static_cast<double>(kBins) - 0.05)));
      double cdf = thr[j];
      size_t i = thr_idx[j];
      while (i + 1 < M && u > cdf + pdf[i]) cdf += pdf[i++];
      return i;
    };

    const double delta_1 = 1.0 - k.KLD_delta;
    const double epsilon_1 = 0.5 / k.KLD_epsilon;
    const size_t min_n = k.KLD_minSampleSize, max_n = k.KLD_maxSampleSize;
    size_t Nx = min_n;
    std::set<std::array<int, 3>> bins;
    std::vector<mrpt::math::TPose2D> out;
    std::vector<mrpt::poses::CPose3D> incrs;
    do {
      const mrpt::poses::CPose3D incr = motion.draw(rng);
      if (low_variance) incrs.push_back(incr);
      const size_t parent = drawParent();
      const mrpt::math::TPose3D np =
          (mrpt::poses::CPose3D(mrpt::math::TPose3D(m_particles[parent].d)) + incr).asTPose();
      out.emplace_back(np);
      const std::array<int, 3> bin{mrpt::round(np.x / k.KLD_binSize_XY), mrpt::round(np.y / k.KLD_binSize_XY),
                                   mrpt::round(np.yaw / k.KLD_binSize_PHI)};
      if (bins.insert(bin).second && bins.size() > 1)
        Nx = static_cast<size_t>(mrpt::round(epsilon_1 * mrpt::math::chi2inv(delta_1, bins.size() - 1)));
    } while (out.size() < std::max(Nx, min_n) && out.size() < max_n);
    if (low_variance) {
      const std::vector<size_t> parents = systematicParents(pdf, out.size(), rng);
      for (size_t j = 0; j < out.size(); ++j)
        out[j] = mrpt::math::TPose2D(
            (mrpt::poses::CPose3D(mrpt::math::TPose3D(m_particles[parents[j]].d)) + incrs[j]).asTPose());
    }
    m_particles.resize(out.size());
    for (size_t i = 0; i < out.size(); ++i) {
      m_particles[i].d = out[i];
      m_particles[i].log_w = 0.0;
    }
  }

  // The particles' weights exp(log_w - max log_w), normalised to sum 1; throws when they sum
  // to zero or to a non-finite value.
  std::vector<double> normalisedWeights() const {
    const size_t M = m_particles.size();
    double max_lw = -std::numeric_limits<double>::infinity();
    for (const auto& p : m_particles) max_lw = std::max(max_lw, p.log_w);
    std::vector<double> pdf(M);
    double sum = 0.0;
    for (size_t i = 0; i < M; ++i) sum += pdf[i] = std::exp(m_particles[i].log_w - max_lw);
    if (!(sum > 0.0) || !std::isfinite(sum)) throw std::runtime_error("particle weights sum to zero or non-finite");
    for (auto& v : pdf) v /= sum;
    return pdf;
  }

  // Systematic (low-variance) selection: n evenly spaced pointers, the first uniform in
  // [0, 1/n), into the CDF of `pdf`; returns the index each pointer lands on.
  static std::vector<size_t> systematicParents(const std::vector<double>& pdf, size_t n, RandomSource& rng) {
    const double inv_n = 1.0 / static_cast<double>(n);
    double target = rng.uniform(0.0, inv_n);
    double cdf = pdf[0];
    std::vector<size_t> idx(n);
    for (size_t k = 0, i = 0; k < n; ++k, target += inv_n) {
      while (target > cdf && i + 1 < pdf.size()) cdf += pdf[++i];
      idx[k] = i;
    }
    return idx;
  }

  // Systematic resampling of the fixed-size set (see predictKld); the copies get equal weights.
  void resampleSystematic(RandomSource& rng) {
    performSubstitution(systematicParents(normalisedWeights(), m_particles.size(), rng));
    for (auto& p : m_particles) p.log_w = 0.0;
  }

  // CParticleFilterCapable::performResampling with computeResampling(prMultinomial): sorted
  // uniforms against the weights' CDF, then performSubstitution. Weights as MRPT leaves them:
  // executeOn() calls performResampling(options) with out_particle_count = 0, and its final
  // "equal weights" loop runs to that 0 (computeResampling only changed its own copy), so
  // each copy keeps its parent's log-weight (checked on MRPT 2.5.8). Kept as it was.
  void resampleMultinomial(RandomSource& rng) {
    const size_t M = m_particles.size();
    double max_lw = -std::numeric_limits<double>::infinity();
    for (const auto& p : m_particles) max_lw = std::max(max_lw, p.log_w);
    std::vector<double> Q(M);
    double sum = 0.0;
    for (size_t i = 0; i < M; ++i) sum += Q[i] = std::exp(m_particles[i].log_w - max_lw);
    if (!(sum > 0.0)) throw std::runtime_error("particle weights sum to zero");
    double acc = 0.0;
    for (size_t i = 0; i < M; ++i) Q[i] = acc += Q[i] * (1.0 / sum);
    Q[M - 1] = 1.1;
    std::vector<double> T(M);
    for (auto& t : T) t = rng.uniform(0.0, 0.999999);
    T.push_back(1.0);
    std::sort(T.begin(), T.end());
    std::vector<size_t> idx(M);
    for (size_t i = 0, j = 0; i < M;) {
      if (T[i] < Q[j])
        idx[i++] = j;
      else
        j = std::min(j + 1, M - 1);
    }
    performSubstitution(idx);
  }
};

struct Localizer::PfImpl {
  mrpt::bayes::CParticleFilter::TParticleFilterOptions pf;  // the options Filter::step() reads
  std::vector<float> table;
  double table_range_max = -1.0;
  LocalizerParams table_params;
  bool table_valid = false;
  std::vector<int> free_cells;  // indices of free cells (for uniform sampling)
  RandomSource rng;  // every random draw of this Localizer (see RandomSource)
};

Localizer::Localizer(const LocalizerParams& params) : impl_(std::make_unique<PfImpl>()) {
  params.validate();
  params_ = params;
}

Localizer::~Localizer() = default;

bool Localizer::setParams(const LocalizerParams& params) {
  params.validate();
  const bool reinit = LocalizerParams::needsReinit(params_, params) && pf_ && state_ != State::Uninitialized;
  params_ = params;
  impl_->table_valid = false;
  if (reinit) {
    const LocalizerEstimate e = last_;
    // The recovery averages describe how well scans fit the map here, not the particle set:
    // they survive a resize. Restarted, w_slow would be seeded by the first update on the
    // fresh set (weighted without motion at the estimate: ~0.94 against ~0.72 in steady
    // tracking); with alpha_slow 0.001 it never comes down, 1 - w_fast/w_slow stays above
    // recovery_threshold and random particles are injected at every update until one in
    // another stretch of a featureless aisle takes over (seen as a 7-20 m jump in
    // localizer_reconfigure.test, about 1 run in 6).
    const double w_slow = w_slow_, w_fast = w_fast_;
    if (e.valid) {
      initGaussianUnchecked(e.pose.x, e.pose.y, e.pose.yaw, std::max(1e-4, e.covariance(0, 0)),
                            std::max(1e-4, e.covariance(1, 1)), std::max(1e-4, e.covariance(2, 2)));
    } else {
      // No estimate yet (still at the prior): resize the particle set, keep its spread.
      std::vector<Pose2> old = particles();
      initGlobal();
      if (!old.empty()) {
        for (size_t i = 0; i < pf_->m_particles.size(); ++i) {
          const Pose2 g = map_->mapToGrid(old[i % old.size()]);
          pf_->m_particles[i].d = mrpt::math::TPose2D(g.x, g.y, g.yaw);
        }
      }
    }
    w_slow_ = w_slow;
    w_fast_ = w_fast;
  }
  return reinit;
}

void Localizer::setMap(const OccupancyGridData& grid) {
  auto m = std::make_unique<GridMap>(grid);  // validates; throws before anything changes
  if (m->freeCells() == 0) throw std::invalid_argument("map: has no free cells");
  map_ = std::move(m);
  impl_->free_cells.clear();
  const auto& d = map_->data().data;
  for (size_t i = 0; i < d.size(); ++i)
    if (d[i] >= 0 && d[i] < 25) impl_->free_cells.push_back(static_cast<int>(i));
  impl_->table_valid = false;
  pf_.reset();
  state_ = State::Uninitialized;
  last_ = LocalizerEstimate{};
}

void Localizer::initCommon() {
  // seed 0: keep the instance's stream (seeded from std::random_device at construction).
  if (params_.seed != 0) impl_->rng.seed(static_cast<uint32_t>(params_.seed));
  pf_ = std::make_unique<Filter>(1);
  pf_->options.metricMap = map_->mrptMap();
  state_ = State::Initializing;
  applyFilterOptions(false);
  have_odom_ = false;
  have_last_odom_ = false;
  rejoining_ = false;
  bad_updates_ = 0;
  good_updates_ = 0;
  updates_since_resample_ = 0;
  w_slow_ = w_fast_ = 0.0;
  last_ = LocalizerEstimate{};
  last_.state = state_;
  // A new initialisation starts a new time line (a re-played log may restart its clock).
  last_stamp_ = -1e300;
}

void Localizer::applyFilterOptions(bool local) {
  auto& o = impl_->pf;
  o.PF_algorithm = mrpt::bayes::CParticleFilter::pfStandardProposal;
  o.resamplingMethod = mrpt::bayes::CParticleFilter::prMultinomial;  // KLD requires it
  o.adaptiveSampleSize = params_.kld_adaptive;
  o.BETA = params_.resample_ess;
  // Local (tracking, rejoining after a jump): the full likelihood; update() tempers it by
  // likelihood_power for a steady-tracking step.
  o.powFactor = local ? 1.0 : params_.init_likelihood_power;
  o.sampleSize = static_cast<unsigned>(params_.max_particles);
  if (pf_) {
    auto& k = pf_->options.KLD_params;
    k.KLD_epsilon = params_.kld_err;
    k.KLD_delta = 0.5 * std::erfc(params_.kld_z / std::sqrt(2.0));  // 1 - Phi(z), as amcl uses kld_z
    k.KLD_binSize_XY = params_.kld_bin_xy;
    k.KLD_binSize_PHI = params_.kld_bin_yaw;
    k.KLD_minSampleSize = static_cast<unsigned>(params_.min_particles);
    k.KLD_maxSampleSize = static_cast<unsigned>(params_.max_particles);
    k.KLD_minSamplesPerBin = 0;
  }
}

std::string Localizer::checkInitialPose(const GridMap* map, double x, double y, double yaw, double cxx, double cyy,
                                        double caa, const InitialPoseFields& f) {
  const std::pair<const char*, double> all[] = {{f.x, x},        {f.y, y},        {f.yaw, yaw},
                                                {f.cov_xx, cxx}, {f.cov_yy, cyy}, {f.cov_aa, caa}};
  for (const auto& [name, v] : all)
    if (!fin(v)) return std::string(name) + " = " + num(v) + " is not finite";
  if (map) {
    const Extent e = map->extent();
    const double m = kInitialPoseMargin;
    if (!(x >= e.x_min - m && x <= e.x_max + m))
      return std::string(f.x) + " = " + num(x) + " m is outside the map [" + num(e.x_min) + ", " + num(e.x_max) +
             "] m plus " + num(m) + " m";
    if (!(y >= e.y_min - m && y <= e.y_max + m))
      return std::string(f.y) + " = " + num(y) + " m is outside the map [" + num(e.y_min) + ", " + num(e.y_max) +
             "] m plus " + num(m) + " m";
  }
  if (!(cxx > 0.0 && cxx <= kMaxInitialVarXY))
    return std::string(f.cov_xx) + " = " + num(cxx) + " m^2 must be in (0, " + num(kMaxInitialVarXY) + "]";
  if (!(cyy > 0.0 && cyy <= kMaxInitialVarXY))
    return std::string(f.cov_yy) + " = " + num(cyy) + " m^2 must be in (0, " + num(kMaxInitialVarXY) + "]";
  if (!(caa > 0.0 && caa <= kMaxInitialVarYaw))
    return std::string(f.cov_aa) + " = " + num(caa) + " rad^2 must be in (0, " + num(kMaxInitialVarYaw) + "]";
  return "";
}

void Localizer::initGaussian(double x, double y, double yaw, double cxx, double cyy, double caa) {
  if (!map_) throw std::invalid_argument("initGaussian: no map");
  const std::string bad = checkInitialPose(map_.get(), x, y, yaw, cxx, cyy, caa);
  if (!bad.empty()) throw std::invalid_argument("initGaussian: " + bad);
  initGaussianUnchecked(x, y, yaw, cxx, cyy, caa);
}

void Localizer::resetClock() {
  last_stamp_ = -1e300;
  last_odom_stamp_ = -1e300;  // the time since the last scan is unknown: fixed jump limits only
}

// The re-initialisation at the current estimate (setParams) comes here directly: its pose and
// spread come from the filter itself (a global set's variance can exceed the bounds above).
void Localizer::initGaussianUnchecked(double x, double y, double yaw, double cxx, double cyy, double caa) {
  if (!fin(x) || !fin(y) || !fin(yaw) || !fin(cxx) || !fin(cyy) || !fin(caa) || cxx < 0 || cyy < 0 || caa < 0)
    throw std::invalid_argument("initGaussian: pose and covariances must be finite, covariances >= 0");
  initCommon();
  const size_t N = static_cast<size_t>(params_.max_particles);
  pf_->m_particles.resize(N);
  std::normal_distribution<double> nd(0.0, 1.0);
  auto& rng = impl_->rng.eng;
  const double sx = std::sqrt(cxx), sy = std::sqrt(cyy), sa = std::sqrt(caa);
  for (size_t i = 0; i < N; ++i) {
    const Pose2 m{x + sx * nd(rng), y + sy * nd(rng), wrapAngle(yaw + sa * nd(rng))};
    const Pose2 g = map_->mapToGrid(m);
    pf_->m_particles[i].d = mrpt::math::TPose2D(g.x, g.y, g.yaw);
    pf_->m_particles[i].log_w = 0.0;
  }
}

void Localizer::initGlobal() {
  if (!map_) throw std::invalid_argument("initGlobal: no map");
  initCommon();
  const size_t N = static_cast<size_t>(params_.max_particles);
  pf_->m_particles.resize(N);
  auto& rng = impl_->rng.eng;
  std::uniform_int_distribution<size_t> cell(0, impl_->free_cells.size() - 1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int W = map_->data().width;
  const double res = map_->resolution();
  for (size_t i = 0; i < N; ++i) {
    const int c = impl_->free_cells[cell(rng)];
    pf_->m_particles[i].d =
        mrpt::math::TPose2D(((c % W) + u01(rng)) * res, ((c / W) + u01(rng)) * res, (2 * u01(rng) - 1) * M_PI);
    pf_->m_particles[i].log_w = 0.0;
  }
}

std::vector<Pose2> Localizer::particles() const {
  std::vector<Pose2> out;
  if (!pf_ || !map_) return out;
  out.reserve(pf_->m_particles.size());
  for (const auto& p : pf_->m_particles) out.push_back(map_->gridToMap({p.d.x, p.d.y, p.d.phi}));
  return out;
}

std::string Localizer::checkScan(const ScanInput& s) {
  if (s.n == 0 || s.ranges == nullptr) return "empty scan";
  // What one update may cost is bounded by laser_max_beams (beams used); the scan size
  // bounds the rest (the message itself, the angle checks).
  if (s.n > kMaxScanBeams)
    return "ranges has " + std::to_string(s.n) + " beams, more than the " + std::to_string(kMaxScanBeams) +
           " a scan may have";
  if (!fin(s.angle_min)) return "angle_min = " + num(s.angle_min) + " is not finite";
  if (!fin(s.angle_increment) || s.angle_increment <= 0.0)
    return "angle_increment = " + num(s.angle_increment) + " must be finite and > 0";
  if (!fin(s.range_max) || s.range_max <= 0.0) return "range_max = " + num(s.range_max) + " must be finite and > 0";
  if (!fin(s.range_min) || s.range_min < 0.0 || s.range_min >= s.range_max)
    return "range_min = " + num(s.range_min) + " must be finite, >= 0 and < range_max = " + num(s.range_max);
  if (!fin(s.stamp)) return "stamp = " + num(s.stamp) + " is not finite";
  if (!std::isnan(s.angle_max)) {
    if (!fin(s.angle_max)) return "angle_max = " + num(s.angle_max) + " is not finite";
    const double expected = (s.angle_max - s.angle_min) / s.angle_increment + 1.0;
    // One beam of slack: drivers round angle_max differently; beam angles come from
    // angle_min + i * angle_increment either way.
    if (std::abs(expected - static_cast<double>(s.n)) > 1.0 + 1e-6)
      return "ranges has " + std::to_string(s.n) + " beams, (angle_max - angle_min)/angle_increment + 1 = " +
             std::to_string(expected);
  }
  if (s.n * s.angle_increment > 2 * M_PI + s.angle_increment + 1e-9) return "scan covers more than 360 degrees";
  return "";
}

// ----------------------------------------------------------------------------- update
double Localizer::matchScore(const Pose2& pose) const {
  if (ex_.empty()) return 0.0;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  int good = 0;
  for (size_t k = 0; k < ex_.size(); ++k) {
    const double mx = pose.x + c * ex_[k] - s * ey_[k], my = pose.y + s * ex_[k] + c * ey_[k];
    if (map_->distance(mx, my) <= params_.match_dist) ++good;
  }
  return static_cast<double>(good) / ex_.size();
}

void Localizer::updateState(double match, double major, double yaw_std, bool with_motion) {
  const bool converged = with_motion &&
      major < params_.converged_xy_std && yaw_std < params_.converged_yaw_std && match >= params_.converged_match;
  const bool bad = match < params_.lost_match;
  bad_updates_ = bad ? bad_updates_ + 1 : 0;
  good_updates_ = converged ? good_updates_ + 1 : 0;
  switch (state_) {
    case State::Initializing:
    case State::Lost:
      if (good_updates_ >= params_.converged_updates) state_ = State::Tracking;
      break;
    case State::Tracking: {
      // A sudden drop of the scan likelihood against its long-term average (amcl's recovery
      // signal) also means lost: a kidnapped robot may still match part of the map.
      const bool likelihood_drop = params_.recovery_alpha_slow > 0.0 && w_slow_ > 0.0 &&
                                   w_fast_ < params_.lost_likelihood_ratio * w_slow_;
      if (bad_updates_ >= params_.lost_updates || major > params_.lost_xy_std || likelihood_drop) {
        state_ = State::Lost;
        good_updates_ = 0;
      }
      break;
    }
    default:
      break;
  }
}

LocalizerEstimate Localizer::summarize(double stamp, const Pose2& odom) const {
  LocalizerEstimate e;
  const auto [cov, mean] = pf_->getCovarianceAndMean();
  const Pose2 gm{mean.x(), mean.y(), wrapAngle(mean.phi())};
  e.pose = map_->gridToMap(gm);
  const double oy = map_->origin().yaw;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  R(0, 0) = std::cos(oy);
  R(0, 1) = -std::sin(oy);
  R(1, 0) = std::sin(oy);
  R(1, 1) = std::cos(oy);
  Eigen::Matrix3d C;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) C(r, c) = cov(r, c);
  e.covariance = R * C * R.transpose();
  errorEllipse(e.covariance(0, 0), e.covariance(0, 1), e.covariance(1, 1), &e.ellipse_major, &e.ellipse_minor,
               &e.ellipse_angle);
  e.particles = static_cast<int>(pf_->m_particles.size());
  e.stamp = stamp;
  e.valid = true;
  e.reason = "ok";
  e.map_to_odom = compose(e.pose, inverse(odom));
  return e;
}

namespace {
// Empty when every number a consumer reads from the estimate is finite, else what is not.
std::string nonFinite(const LocalizerEstimate& e) {
  if (!fin(e.pose.x) || !fin(e.pose.y) || !fin(e.pose.yaw))
    return "pose (" + num(e.pose.x) + ", " + num(e.pose.y) + ", " + num(e.pose.yaw) + ")";
  for (int i = 0; i < 9; ++i)
    if (!fin(e.covariance(i))) return "covariance entry " + std::to_string(i) + " = " + num(e.covariance(i));
  if (!fin(e.map_to_odom.x) || !fin(e.map_to_odom.y) || !fin(e.map_to_odom.yaw)) return "map -> odom";
  if (!fin(e.ellipse_major) || !fin(e.ellipse_minor) || !fin(e.ellipse_angle)) return "error ellipse";
  return "";
}

// Empty when a planar pose is finite and within `limit` (m) in x and y, else the reason.
std::string checkPose(const Pose2& p, double limit, const char* what) {
  const std::pair<const char*, double> xyz[] = {{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}};
  for (const auto& [name, v] : xyz)
    if (!fin(v)) return std::string(what) + " " + name + " = " + num(v) + " is not finite";
  for (int k = 0; k < 2; ++k)
    if (std::abs(xyz[k].second) > limit)
      return std::string(what) + " " + xyz[k].first + " = " + num(xyz[k].second) + " m is beyond +-" + num(limit) +
             " m";
  return "";
}
}  // namespace

LocalizerEstimate Localizer::update(const Pose2& odom, const ScanInput& scan, const Pose2& laser) {
  LocalizerEstimate rej = last_;
  rej.valid = false;
  rej.filter_updated = false;
  rej.odom_jump = false;
  rej.injected = 0;
  rej.stamp = scan.stamp;
  rej.state = state_;
  auto reject = [&](const std::string& why) {
    rej.reason = why;
    return rej;
  };
  if (!map_) return reject("no map");
  if (!pf_ || state_ == State::Uninitialized) return reject("not initialised");
  const std::string bad = checkScan(scan);
  if (!bad.empty()) return reject(bad);
  // Finite but absurd odometry (1e300 m) overflows the motion covariance; 1e6 m is more than
  // any odometry drifts, and keeps map -> odom = pose (+) odom^-1 precise to well below a mm.
  std::string bad_pose = checkPose(odom, kMaxOdomCoordinate, "odometry pose (odom -> base_link)");
  if (!bad_pose.empty()) return reject(bad_pose);
  bad_pose = checkPose(laser, kMaxLaserOffset, "laser pose (base_link -> laser)");
  if (!bad_pose.empty()) return reject(bad_pose);
  if (scan.stamp < last_stamp_)
    return reject("stamp " + std::to_string(scan.stamp) + " is older than the last one " + std::to_string(last_stamp_));

  // Beam selection (amcl: evenly spaced over all beams, invalid ones then skipped) and end
  // points in base_link. Everything below works on locals and on the particle set, which is
  // restored if the step fails: the state is committed only at the end.
  std::vector<double> ex, ey;
  const size_t want = std::min<size_t>(scan.n, static_cast<size_t>(params_.laser_max_beams));
  const double step = want > 1 ? static_cast<double>(scan.n - 1) / static_cast<double>(want - 1) : 1.0;
  ex.reserve(want);
  ey.reserve(want);
  const double lc = std::cos(laser.yaw), ls = std::sin(laser.yaw);
  for (size_t k = 0; k < want; ++k) {
    const size_t i = std::min(scan.n - 1, static_cast<size_t>(std::lround(k * step)));
    const float r = scan.ranges[i];
    if (!std::isfinite(r) || r <= 0.f || r < scan.range_min || r >= scan.range_max) continue;
    const double a = scan.angle_min + i * scan.angle_increment;
    const double bx = r * std::cos(a), by = r * std::sin(a);
    ex.push_back(laser.x + lc * bx - ls * by);
    ey.push_back(laser.y + ls * bx + lc * by);
  }
  if (ex.empty()) return reject("no valid returns among the selected beams");

  const LocalizerParams& P = params_;
  // An increment between two consecutive scans beyond what the robot can do is a fault of the
  // odometry source (a reset, a teleport, a bag loop), not motion.
  bool jump = false;
  std::string jump_what;
  if (have_last_odom_) {
    const Pose2 d = between(last_odom_, odom);
    const double dxy = std::hypot(d.x, d.y);
    // The limits grow with the time between the scans: 2 m between two scans 40 ms apart is a
    // fault, 8 m between two keyframes 6 s apart is driving. Without a time line (after
    // resetClock) only the fixed limits apply.
    const double dt = last_odom_stamp_ > -1e300 ? std::max(0.0, scan.stamp - last_odom_stamp_) : 0.0;
    const double lim_xy = std::max(P.max_odom_jump_xy, P.max_odom_speed * dt);
    const double lim_yaw = std::max(P.max_odom_jump_yaw, P.max_odom_yaw_rate * dt);
    if ((P.max_odom_jump_xy > 0.0 && dxy > lim_xy) || (P.max_odom_jump_yaw > 0.0 && std::abs(d.yaw) > lim_yaw))
      jump = true;
    jump_what = "odometry jump of " + num(dxy) + " m / " + num(d.yaw) + " rad between two scans " + num(dt) +
                " s apart (limits " + num(lim_xy) + " m / " + num(lim_yaw) + " rad)";
  }
  // At a jump the prediction's reference is re-based: the increment since the last update is lost.
  const Pose2 ref = jump ? odom : odom_at_update_;
  const Pose2 incr = between(ref, odom);
  const bool moved = std::hypot(incr.x, incr.y) >= P.update_min_d || std::abs(incr.yaw) >= P.update_min_a;
  // Until the filter tracks, every scan updates it (as amcl forces an update after an
  // initial pose): a robot that waits for a reliable pose before it moves would otherwise
  // never get one.
  if (!jump && have_odom_ && !moved && state_ == State::Tracking) {
    // Carry the last filter estimate forward by odometry.
    LocalizerEstimate e = last_;
    e.pose = compose(map_to_odom_, odom);
    e.stamp = scan.stamp;
    e.filter_updated = false;
    e.odom_jump = false;
    e.injected = 0;
    e.reason = "no_motion";
    e.valid = true;
    e.beams_used = static_cast<int>(ex.size());
    e.state = state_;
    const std::string nf = nonFinite(e);
    if (!nf.empty()) return reject("carried estimate not finite: " + nf);
    last_stamp_ = scan.stamp;
    last_odom_ = odom;
    last_odom_stamp_ = scan.stamp;
    have_last_odom_ = true;
    ex_.swap(ex);
    ey_.swap(ey);
    e.match_score = matchScore(e.pose);
    return e;
  }

  // Likelihood table for this range_max / laser model (amcl's field, as log-likelihoods).
  auto& I = *impl_;
  if (!I.table_valid || I.table_range_max != scan.range_max || I.table_params.laser_z_hit != P.laser_z_hit ||
      I.table_params.laser_z_rand != P.laser_z_rand || I.table_params.laser_sigma_hit != P.laser_sigma_hit ||
      I.table_params.laser_likelihood_max_dist != P.laser_likelihood_max_dist ||
      I.table_params.laser_cube_sum != P.laser_cube_sum) {
    const auto& dc = map_->distanceCells();
    const double res = map_->resolution();
    const double denom = 2.0 * P.laser_sigma_hit * P.laser_sigma_hit;
    const double zr = P.laser_z_rand / scan.range_max;
    auto f = [&](double d) {
      d = std::min(d, P.laser_likelihood_max_dist);
      const double pz = P.laser_z_hit * std::exp(-d * d / denom) + zr;
      return static_cast<float>(P.laser_cube_sum ? pz * pz * pz : std::log(pz));
    };
    I.table.resize(dc.size());
    for (size_t i = 0; i < dc.size(); ++i) I.table[i] = f(dc[i] * res);
    pf_->outside = f(P.laser_likelihood_max_dist);
    I.table_range_max = scan.range_max;
    I.table_params = P;
    I.table_valid = true;
  }
  pf_->table = &I.table;
  pf_->cube_sum = P.laser_cube_sum;
  pf_->cells = map_->data().data.data();
  pf_->W = map_->data().width;
  pf_->H = map_->data().height;
  pf_->inv_res = 1.0 / map_->resolution();
  pf_->ex = ex.data();
  pf_->ey = ey.data();
  pf_->nb = ex.size();
  pf_->acc_wl = pf_->acc_w = 0.0;
  pf_->temper_ess = P.temper_ess;
  pf_->temper_max_stages = P.temper_max_stages;

  // After a jump the filter is not trusted (not Tracking) but still local: the full
  // likelihood pulls the widened cloud back together; tempering is for global hypotheses.
  applyFilterOptions(state_ == State::Tracking || rejoining_ || jump);
  auto& opts = I.pf;
  int since_resample = updates_since_resample_;
  if (!P.kld_adaptive) {
    ++since_resample;
    opts.BETA = (since_resample >= P.resample_interval) ? P.resample_ess : 0.0;
  }

  const auto saved = pf_->m_particles;  // restored if anything below fails
  auto fail = [&](const std::string& why) {
    pf_->m_particles = saved;
    return reject(why);
  };

  if (jump) {
    // Local relocalisation: the robot is near where the filter had it, how near is unknown.
    for (auto& part : pf_->m_particles) {
      part.d.x += P.odom_jump_spread_xy * I.rng.normal();
      part.d.y += P.odom_jump_spread_xy * I.rng.normal();
      part.d.phi = wrapAngle(part.d.phi + P.odom_jump_spread_yaw * I.rng.normal());
    }
  }

  // The likelihood hook reads the prepared end points; the motion model is the odometry
  // increment's Gaussian. Filter::step() draws from this instance's generator only.
  double ess = NAN;
  const bool with_motion = have_odom_ && !jump;
  try {
    if (with_motion) {
      // A large increment (sparse scans) is predicted as the sub-steps of at most
      // odom_noise_step_d / _a it is made of, each with amcl's noise: alpha x motion^2 per
      // sub-step adds up linearly over the increment, with the lateral spread that heading
      // noise builds along the way, instead of growing with its square.
      const MotionSplit split = splitIncrement(incr, P.odom_noise_step_d, P.odom_noise_step_a);
      // Steady tracking over one normal odometry step: the scan tempered by likelihood_power.
      // Scans 4 cm apart see the same beams against the same map errors; counted as
      // independent evidence at every update, the few beams that disagree with the map where
      // the robot is (a beam grazing a cage face far ahead, the row ends behind) drag the
      // estimate along an aisle that the scan barely observes. A longer increment (sparse
      // scans) is weighed in full: the motion prior is wide and the scan must decide.
      if (state_ == State::Tracking && !rejoining_ && split.steps <= 1) opts.powFactor = P.likelihood_power;
      GaussianPoseSampler motion;
      motion.setSteps(split.steps);
      std::string why;
      if (!motion.set(split.step, odometryCovariance(split.step, P), &why))
        return fail("motion model of the odometry increment (" + num(incr.x) + ", " + num(incr.y) + ", " +
                    num(incr.yaw) + "): " + why);
      ess = pf_->step(&motion, opts, I.rng, P.low_variance_resampling);
    } else {
      // First scan after an initialisation or a jump: weight only, no motion.
      ess = pf_->step(nullptr, opts, I.rng, P.low_variance_resampling);
    }
  } catch (const std::exception& ex_mrpt) {
    // Should not happen with validated input; keep the caller alive and say so.
    return fail(std::string("particle filter failed: ") + ex_mrpt.what());
  }

  // Recovery (amcl's w_slow / w_fast on the mean per-beam likelihood).
  int injected = 0;
  double w_slow = w_slow_, w_fast = w_fast_;
  const double w_avg = pf_->acc_w > 0 ? pf_->acc_wl / pf_->acc_w : 0.0;
  if (P.recovery_alpha_slow > 0.0 && w_avg > 0.0 && fin(w_avg)) {
    w_slow = (w_slow == 0.0) ? w_avg : w_slow + P.recovery_alpha_slow * (w_avg - w_slow);
    w_fast = (w_fast == 0.0) ? w_avg : w_fast + P.recovery_alpha_fast * (w_avg - w_fast);
    const double p_inject = std::max(0.0, 1.0 - w_fast / w_slow);
    if (p_inject > P.recovery_threshold && !I.free_cells.empty()) {
      auto& parts = pf_->m_particles;
      const size_t N = parts.size();
      const size_t cap = static_cast<size_t>(P.max_particles);
      // Fixed size: replace. Adaptive: append while the set is below max_particles (KLD
      // shrinks it back), replace beyond that, so that the set never exceeds max_particles.
      const size_t n_inj = P.kld_adaptive ? std::min(static_cast<size_t>(p_inject * P.max_particles), cap)
                                          : static_cast<size_t>(p_inject * N);
      const size_t n_append = P.kld_adaptive ? std::min(n_inj, cap > N ? cap - N : size_t{0}) : size_t{0};
      // Weights are normalised (best = 0). An injected sample is weighted by its own scan
      // likelihood relative to the best particle's, as if both had the same prior share:
      // a random sample where the scan fits takes over at the next resampling, one where it
      // does not is negligible.
      size_t best = 0;
      for (size_t k = 1; k < N; ++k)
        if (parts[k].log_w > parts[best].log_w) best = k;
      const double lw_best = parts[best].log_w;
      const double ll_best = pf_->logLik(parts[best].d.x, parts[best].d.y, parts[best].d.phi);
      std::uniform_int_distribution<size_t> cell(0, I.free_cells.size() - 1);
      std::uniform_int_distribution<size_t> pick(0, N - 1);
      std::uniform_real_distribution<double> u01(0.0, 1.0);
      const int W = map_->data().width;
      const double res = map_->resolution();
      for (size_t k = 0; k < n_inj; ++k) {
        const int c = I.free_cells[cell(I.rng.eng)];
        const double gx = ((c % W) + u01(I.rng.eng)) * res, gy = ((c / W) + u01(I.rng.eng)) * res;
        const double ga = (2 * u01(I.rng.eng) - 1) * M_PI;
        const double lw = lw_best + opts.powFactor * (pf_->logLik(gx, gy, ga) - ll_best);
        if (k < n_append) {
          parts.emplace_back();
          parts.back().d = mrpt::math::TPose2D(gx, gy, ga);
          parts.back().log_w = lw;
        } else {
          auto& q = parts[pick(I.rng.eng)];
          q.d = mrpt::math::TPose2D(gx, gy, ga);
          q.log_w = lw;
        }
      }
      injected = static_cast<int>(n_inj);
      pf_->normalizeWeights();
    }
  }

  LocalizerEstimate e = summarize(scan.stamp, odom);
  const std::string nf = nonFinite(e);
  if (!nf.empty()) return fail("filter estimate not finite: " + nf);

  // Commit.
  if (!P.kld_adaptive && opts.BETA > 0.0) since_resample = 0;
  updates_since_resample_ = since_resample;
  w_slow_ = w_slow;
  w_fast_ = w_fast;
  last_stamp_ = scan.stamp;
  last_odom_ = odom;
  last_odom_stamp_ = scan.stamp;
  have_last_odom_ = true;
  odom_at_update_ = odom;
  have_odom_ = true;
  map_to_odom_ = e.map_to_odom;
  ex_.swap(ex);
  ey_.swap(ey);
  if (jump) {
    if (state_ == State::Tracking) state_ = State::Lost;
    good_updates_ = 0;
    rejoining_ = true;
  }

  e.filter_updated = true;
  e.odom_jump = jump;
  e.injected = injected;
  e.ess = ess;
  e.tempering_stages = pf_->temper_stages;
  e.w_slow = w_slow_;
  e.w_fast = w_fast_;
  e.beams_used = static_cast<int>(ex_.size());
  e.match_score = matchScore(e.pose);
  updateState(e.match_score, e.ellipse_major, std::sqrt(std::max(0.0, e.covariance(2, 2))), with_motion);
  e.state = state_;
  if (state_ == State::Tracking || bad_updates_ >= P.lost_updates) rejoining_ = false;
  if (jump) e.reason = jump_what + ": prediction skipped, cloud widened, " + toString(state_) + " until converged";
  last_ = e;
  return e;
}

}  // namespace composite_nav
