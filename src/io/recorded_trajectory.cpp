#include "so3nmpc/io/recorded_trajectory.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string_view>

#include "so3nmpc/control/trajectories.hpp"
#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {
namespace {

struct RawSample {
  double t_s;
  Vec3 p_W;
  int line;
};

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string_view> splitFields(std::string_view line, bool comma) {
  std::vector<std::string_view> out;
  if (comma) {
    std::size_t start = 0;
    while (true) {
      const auto pos = line.find(',', start);
      out.push_back(trim(line.substr(start, pos == std::string_view::npos ? pos : pos - start)));
      if (pos == std::string_view::npos) break;
      start = pos + 1;
    }
  } else {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      const std::size_t b = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
      if (i > b) out.push_back(line.substr(b, i - b));
    }
  }
  return out;
}

template <class T>
bool parseNumber(std::string_view s, T* out) {
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

const char* kColumnNames[4] = {"timestamp", "x", "y", "z"};

/// Rows of (time relative to the first row, position) with their line numbers.
std::vector<RawSample> parseRows(const std::string& text, const std::string& source,
                                 TrajectoryFormat format) {
  std::vector<RawSample> rows;
  std::istringstream in(text);
  std::string line_text;
  int line = 0;
  bool comma = format == TrajectoryFormat::kEuroc;
  bool decided = format != TrajectoryFormat::kAuto;
  std::int64_t t0_ns = 0;
  double t0_s = 0.0;
  while (std::getline(in, line_text)) {
    ++line;
    const std::string_view l = trim(line_text);
    if (l.empty() || l.front() == '#' || l.front() == '%') continue;
    if (!decided) {
      comma = l.find(',') != std::string_view::npos;
      decided = true;
    }
    const std::vector<std::string_view> f = splitFields(l, comma);
    if (f.size() < 4) {
      throw ConfigError(source, "",
                        "expected at least 4 " + std::string(comma ? "comma" : "whitespace") +
                            "-separated columns (time, x, y, z), got " + std::to_string(f.size()),
                        line);
    }
    RawSample s;
    s.line = line;
    if (comma) {
      // EuRoC: integer nanoseconds; differences are taken in integers so 1.4e18 keeps its ns.
      std::int64_t t_ns = 0;
      double t_ns_d = 0.0;
      if (parseNumber(f[0], &t_ns)) {
        if (rows.empty()) t0_ns = t_ns;
        s.t_s = static_cast<double>(t_ns - t0_ns) * 1e-9;
      } else if (parseNumber(f[0], &t_ns_d) && std::isfinite(t_ns_d)) {
        if (rows.empty()) t0_s = t_ns_d * 1e-9;
        s.t_s = t_ns_d * 1e-9 - t0_s;
      } else {
        throw ConfigError(source, "timestamp",
                          "expected a time in nanoseconds, got '" + std::string(f[0]) + "'", line);
      }
    } else {
      double t = 0.0;
      if (!parseNumber(f[0], &t) || !std::isfinite(t))
        throw ConfigError(source, "timestamp",
                          "expected a time in seconds, got '" + std::string(f[0]) + "'", line);
      if (rows.empty()) t0_s = t;
      s.t_s = t - t0_s;
    }
    for (int k = 1; k <= 3; ++k) {
      double v = 0.0;
      if (!parseNumber(f[static_cast<std::size_t>(k)], &v) || !std::isfinite(v))
        throw ConfigError(source, kColumnNames[k],
                          "expected a finite position in metres, got '" +
                              std::string(f[static_cast<std::size_t>(k)]) + "'",
                          line);
      s.p_W(k - 1) = v;
    }
    if (!rows.empty() && !(s.t_s > rows.back().t_s)) {
      std::ostringstream e;
      e << std::setprecision(12) << "timestamp " << s.t_s << " s (from the first row) is not after "
        << "the previous row's " << rows.back().t_s << " s (line " << rows.back().line << ")";
      throw ConfigError(source, "timestamp", e.str(), line);
    }
    rows.push_back(s);
  }
  return rows;
}

double median(std::vector<double>& v) {
  const std::size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2), v.end());
  const double hi = v[n / 2];
  if (n % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2)));
}

/// Hampel test over +-window seconds: a coordinate farther than max(threshold, 3 x 1.4826 x MAD)
/// from its neighbourhood's median is a glitch. Glitches are replaced by linear interpolation
/// between the nearest good samples of that coordinate (the median itself would be off by a
/// sample step on a moving trajectory, which the derivatives would amplify). Returns the number
/// of samples changed.
int removeOutliers(std::vector<RawSample>& rows, double window_s, double threshold_m) {
  if (window_s <= 0.0) return 0;
  const std::size_t n = rows.size();
  std::vector<char> bad(3 * n, 0);
  std::vector<double> vals, dev;
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (rows[lo].t_s < rows[i].t_s - window_s) ++lo;
    while (hi + 1 < n && rows[hi + 1].t_s <= rows[i].t_s + window_s) ++hi;
    if (hi - lo + 1 < 3) continue;
    for (int k = 0; k < 3; ++k) {
      vals.clear();
      for (std::size_t j = lo; j <= hi; ++j) vals.push_back(rows[j].p_W(k));
      const double med = median(vals);
      dev.clear();
      for (std::size_t j = lo; j <= hi; ++j) dev.push_back(std::abs(rows[j].p_W(k) - med));
      const double mad = median(dev);
      if (std::abs(rows[i].p_W(k) - med) > std::max(threshold_m, 3.0 * 1.4826 * mad))
        bad[3 * i + static_cast<std::size_t>(k)] = 1;
    }
  }
  int changed = 0;
  for (int k = 0; k < 3; ++k) {
    const auto isBad = [&](std::size_t i) { return bad[3 * i + static_cast<std::size_t>(k)] != 0; };
    for (std::size_t i = 0; i < n;) {
      if (!isBad(i)) {
        ++i;
        continue;
      }
      std::size_t e = i;  // [i, e) is a run of glitches
      while (e < n && isBad(e)) ++e;
      const bool has_left = i > 0, has_right = e < n;
      for (std::size_t j = i; j < e; ++j) {
        if (has_left && has_right) {
          const RawSample &a = rows[i - 1], &b = rows[e];
          const double s = (rows[j].t_s - a.t_s) / (b.t_s - a.t_s);
          rows[j].p_W(k) = (1.0 - s) * a.p_W(k) + s * b.p_W(k);
        } else if (has_left) {
          rows[j].p_W(k) = rows[i - 1].p_W(k);
        } else if (has_right) {
          rows[j].p_W(k) = rows[e].p_W(k);
        }
      }
      i = e;
    }
  }
  for (std::size_t i = 0; i < n; ++i) changed += (bad[3 * i] || bad[3 * i + 1] || bad[3 * i + 2]) ? 1 : 0;
  return changed;
}

/// Savitzky-Golay weights: w[(u + m) * 4 + q] is the row that gives the q-th derivative
/// (per unit grid step) at offset u in [-m, m] from the centre of a (2m+1)-point window.
std::vector<Eigen::RowVectorXd> savitzkyGolayWeights(int m, int order) {
  const int n = 2 * m + 1;
  Eigen::MatrixXd V(n, order + 1);
  for (int i = 0; i < n; ++i) {
    const double x = static_cast<double>(i - m) / m;  // scaled to [-1, 1] for conditioning
    double p = 1.0;
    for (int k = 0; k <= order; ++k, p *= x) V(i, k) = p;
  }
  // Coefficients c = P y of the least-squares polynomial in x.
  const Eigen::MatrixXd P = V.householderQr().solve(Eigen::MatrixXd::Identity(n, n));
  std::vector<Eigen::RowVectorXd> w(static_cast<std::size_t>(n * 4));
  for (int u = -m; u <= m; ++u) {
    const double x = static_cast<double>(u) / m;
    for (int q = 0; q < 4; ++q) {
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
      for (int k = q; k <= order; ++k) {
        double c = 1.0;  // k! / (k - q)! x^(k - q)
        for (int r = 0; r < q; ++r) c *= (k - r);
        c *= std::pow(x, k - q);
        row += c * P.row(k);
      }
      // d/dx -> d/d(step): x = step / m.
      w[static_cast<std::size_t>((u + m) * 4 + q)] = row / std::pow(static_cast<double>(m), q);
    }
  }
  return w;
}

/// Smoothed value and derivatives 1..3 (per second) of a uniformly sampled signal.
void smooth(const std::vector<double>& y, const std::vector<Eigen::RowVectorXd>& w, int m,
            double h, std::vector<double> out[4]) {
  const int N = static_cast<int>(y.size());
  for (int q = 0; q < 4; ++q) out[q].assign(y.size(), 0.0);
  for (int i = 0; i < N; ++i) {
    const int c = std::clamp(i, m, N - 1 - m);  // window centre
    const int u = i - c;
    const Eigen::Map<const Eigen::VectorXd> seg(y.data() + (c - m), 2 * m + 1);
    for (int q = 0; q < 4; ++q)
      out[q][static_cast<std::size_t>(i)] =
          w[static_cast<std::size_t>((u + m) * 4 + q)].dot(seg) / std::pow(h, q);
  }
}

void checkOptions(const RecordedTrajectoryOptions& o, const std::string& source) {
  auto bad = [&](const char* field, const std::string& problem) {
    throw ConfigError(source, field, problem);
  };
  auto num = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  if (!(std::isfinite(o.sample_period_s) && o.sample_period_s > 0.0))
    bad("sample_period_s", "must be positive, got " + num(o.sample_period_s));
  if (o.polynomial_order < 3 || o.polynomial_order > 8)
    bad("polynomial_order", "must be in [3, 8], got " + std::to_string(o.polynomial_order));
  if (!(std::isfinite(o.smoothing_window_s) &&
        o.smoothing_window_s >= (o.polynomial_order + 2) * o.sample_period_s))
    bad("smoothing_window_s", "must span at least polynomial_order + 2 grid samples (" +
                                  num((o.polynomial_order + 2) * o.sample_period_s) + " s), got " +
                                  num(o.smoothing_window_s));
  if (!(std::isfinite(o.outlier_threshold_m) && o.outlier_threshold_m > 0.0))
    bad("outlier_threshold_m", "must be positive, got " + num(o.outlier_threshold_m));
  if (!(std::isfinite(o.outlier_window_s) && o.outlier_window_s >= 0.0))
    bad("outlier_window_s", "must be >= 0, got " + num(o.outlier_window_s));
  if (!(std::isfinite(o.max_gap_s) && o.max_gap_s > 0.0))
    bad("max_gap_s", "must be positive, got " + num(o.max_gap_s));
  if (!(std::isfinite(o.time_scale) && o.time_scale > 0.0))
    bad("time_scale", "must be positive, got " + num(o.time_scale));
  if (!std::isfinite(o.start_time_s)) bad("start_time_s", "must be finite");
  if (!o.offset_W.allFinite()) bad("offset_W", "must be finite");
  if (!(std::isfinite(o.min_heading_speed_m_s) && o.min_heading_speed_m_s >= 0.0))
    bad("min_heading_speed_m_s", "must be >= 0, got " + num(o.min_heading_speed_m_s));
}

}  // namespace

RecordedTrajectory parseRecordedTrajectory(const std::string& text, const std::string& source,
                                           const RecordedTrajectoryOptions& o) {
  checkOptions(o, source);
  std::vector<RawSample> rows = parseRows(text, source, o.format);
  if (rows.size() < 2) throw ConfigError(source, "", "needs at least two samples, got " +
                                                         std::to_string(rows.size()));
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].t_s - rows[i - 1].t_s > o.max_gap_s) {
      std::ostringstream e;
      e << "a gap of " << rows[i].t_s - rows[i - 1].t_s << " s between samples (max_gap_s is "
        << o.max_gap_s << ")";
      throw ConfigError(source, "timestamp", e.str(), rows[i].line);
    }
  }
  RecordedTrajectory tr;
  tr.source_ = source;
  tr.outliers_ = removeOutliers(rows, o.outlier_window_s, o.outlier_threshold_m);

  // Uniform grid over the recording.
  const double h = o.sample_period_s;
  const std::size_t N = static_cast<std::size_t>(std::floor(rows.back().t_s / h + 1e-9)) + 1;
  const int m = std::max(o.polynomial_order / 2 + 1,
                         static_cast<int>(std::lround(0.5 * o.smoothing_window_s / h)));
  if (N < static_cast<std::size_t>(2 * m + 1)) {
    std::ostringstream e;
    e << "the recording lasts " << rows.back().t_s << " s, shorter than smoothing_window_s ("
      << o.smoothing_window_s << " s)";
    throw ConfigError(source, "", e.str());
  }
  std::vector<double> axis[3];
  for (auto& a : axis) a.resize(N);
  std::size_t r = 0;
  for (std::size_t k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * h;
    while (r + 2 < rows.size() && rows[r + 1].t_s <= t) ++r;
    const double s = std::clamp((t - rows[r].t_s) / (rows[r + 1].t_s - rows[r].t_s), 0.0, 1.0);
    for (int d = 0; d < 3; ++d)
      axis[d][k] = (1.0 - s) * rows[r].p_W(d) + s * rows[r + 1].p_W(d);
  }

  const std::vector<Eigen::RowVectorXd> w = savitzkyGolayWeights(m, o.polynomial_order);
  std::vector<double> sm[3][4];
  for (int d = 0; d < 3; ++d) smooth(axis[d], w, m, h, sm[d]);

  const double ts = o.time_scale;
  tr.dt_ = h * ts;
  tr.start_s_ = o.start_time_s;
  tr.p_.resize(N);
  tr.v_.resize(N);
  tr.a_.resize(N);
  tr.j_.resize(N);
  const Vec3 shift = o.offset_W - (o.start_at_origin
                                       ? Vec3(sm[0][0][0], sm[1][0][0], sm[2][0][0])
                                       : Vec3::Zero());
  for (std::size_t k = 0; k < N; ++k) {
    for (int d = 0; d < 3; ++d) {
      tr.p_[k](d) = sm[d][0][k];
      tr.v_[k](d) = sm[d][1][k] / ts;
      tr.a_[k](d) = sm[d][2][k] / (ts * ts);
      tr.j_[k](d) = sm[d][3][k] / (ts * ts * ts);
    }
    tr.p_[k] += shift;
    tr.max_accel_ = std::max(tr.max_accel_, tr.a_[k].norm());
    tr.max_speed_ = std::max(tr.max_speed_, tr.v_[k].norm());
  }

  // Heading along the smoothed horizontal velocity, with its exact rate
  // (v_x a_y - v_y a_x) / |v_xy|^2, wherever the recorded speed reaches min_heading_speed.
  // Slower stretches (hover, turnarounds) have no direction of travel: the heading turns there at
  // a constant rate from the last heading before to the first after (shortest way), so it never
  // jumps; before the first and after the last fast sample it is held (0 if it never moves).
  tr.yaw_.assign(N, 0.0);
  tr.yaw_rate_.assign(N, 0.0);
  std::vector<char> fast(N, 0);
  for (std::size_t k = 0; k < N; ++k) {
    double yaw = 0.0, rate = 0.0;
    // Compared at the recorded speed: how well the direction is known does not change with
    // time scaling.
    if (headingFromVelocity(tr.v_[k] * ts, tr.a_[k] * (ts * ts), o.min_heading_speed_m_s, &yaw,
                            &rate)) {
      fast[k] = 1;
      tr.yaw_[k] = yaw;
      tr.yaw_rate_[k] = rate / ts;
    }
  }
  std::size_t last_fast = N;  // none yet
  for (std::size_t k = 0; k < N; ++k) {
    if (!fast[k]) continue;
    if (last_fast == N) {
      for (std::size_t i = 0; i < k; ++i) tr.yaw_[i] = tr.yaw_[k];
    } else {
      // Unwrap against the previous fast sample, filling any slow gap in between.
      const double y0 = tr.yaw_[last_fast];
      const double y1 = y0 + so3::wrapAngle(tr.yaw_[k] - y0);
      tr.yaw_[k] = y1;
      const std::size_t gap = k - last_fast;
      if (gap > 1) {
        const double rate = (y1 - y0) / (static_cast<double>(gap) * tr.dt_);
        for (std::size_t i = last_fast + 1; i < k; ++i) {
          tr.yaw_[i] = y0 + (y1 - y0) * static_cast<double>(i - last_fast) / static_cast<double>(gap);
          tr.yaw_rate_[i] = rate;
        }
      }
    }
    last_fast = k;
  }
  if (last_fast != N)
    for (std::size_t i = last_fast + 1; i < N; ++i) tr.yaw_[i] = tr.yaw_[last_fast];

  if (o.envelope) {
    const ThrustEnvelope& env = *o.envelope;
    for (std::size_t k = 0; k < N; ++k) {
      const std::string why = env.violation(tr.a_[k]);
      if (why.empty()) continue;
      // Slowing down by f divides every acceleration by f^2; find the smallest f that fits.
      auto fits = [&](double f) {
        for (std::size_t i = 0; i < N; ++i)
          if (!env.violation(tr.a_[i] / (f * f)).empty()) return false;
        return true;
      };
      double lo = 1.0, hi = 2.0;
      while (!fits(hi) && hi < 1e3) hi *= 2.0;
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        (fits(mid) ? hi : lo) = mid;
      }
      std::ostringstream e;
      e << std::fixed << std::setprecision(3) << "the vehicle cannot fly this reference: at t = "
        << tr.start_s_ + static_cast<double>(k) * tr.dt_ << " s (" << static_cast<double>(k) * h
        << " s into the recording) the " << why << "; time_scale >= "
        << std::ceil(ts * hi * 100.0) / 100.0 << " would fit";
      throw ConfigError(source, "", e.str());
    }
  }
  return tr;
}

RecordedTrajectory loadRecordedTrajectory(const std::string& path,
                                          const RecordedTrajectoryOptions& options) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError(path, "", "cannot open the file");
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw ConfigError(path, "", "cannot read the file");
  return parseRecordedTrajectory(ss.str(), path, options);
}

FlatReference RecordedTrajectory::sample(double t_s, const StateEstimate& /*x*/) {
  return at(t_s);
}

FlatReference RecordedTrajectory::at(double t_s) const {
  FlatReference r;
  const std::size_t N = p_.size();
  const double tau = (t_s - start_s_) / dt_;
  if (!(tau > 0.0) || !(tau < static_cast<double>(N - 1))) {
    // Outside the recording (or NaN time): at rest on the nearer end.
    const std::size_t k = tau >= static_cast<double>(N - 1) ? N - 1 : 0;
    r.p_W = p_[k];
    r.yaw_rad = so3::wrapAngle(yaw_[k]);
    return r;
  }
  const std::size_t k = static_cast<std::size_t>(tau);
  const double s = tau - static_cast<double>(k), s2 = s * s, s3 = s2 * s;
  // Cubic Hermite on each quantity with its own derivative as the tangent.
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
               h11 = s3 - s2;
  const double dt = dt_;
  r.p_W = h00 * p_[k] + h10 * dt * v_[k] + h01 * p_[k + 1] + h11 * dt * v_[k + 1];
  r.v_W = h00 * v_[k] + h10 * dt * a_[k] + h01 * v_[k + 1] + h11 * dt * a_[k + 1];
  r.a_W = h00 * a_[k] + h10 * dt * j_[k] + h01 * a_[k + 1] + h11 * dt * j_[k + 1];
  r.j_W = (1.0 - s) * j_[k] + s * j_[k + 1];
  r.yaw_rad = so3::wrapAngle(h00 * yaw_[k] + h10 * dt * yaw_rate_[k] + h01 * yaw_[k + 1] +
                             h11 * dt * yaw_rate_[k + 1]);
  r.yaw_rate_rad_s = (1.0 - s) * yaw_rate_[k] + s * yaw_rate_[k + 1];
  return r;
}

}  // namespace so3nmpc
