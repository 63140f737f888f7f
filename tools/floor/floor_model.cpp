#include "floor_model.hpp"

#include "so3nmpc/io/vehicle_config.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace so3floor {

FloorVehicle fromVehicle(const so3nmpc::Vehicle& lib) {
  FloorVehicle v;
  const so3nmpc::VehicleParams& p = lib.params();
  v.name = p.name;
  v.m = p.mass_kg;
  v.J = lib.inertia();
  v.Jinv = lib.inertiaInverse();
  v.n = lib.rotorCount();
  v.A = lib.allocation();  // rows [T; Mx; My; Mz], the library's convention
  v.fmin = p.f_min_N;
  v.fmax = p.f_max_N;
  v.tau_up = p.motor_tau_up_s;
  v.tau_down = p.motor_tau_down_s;
  return v;
}

FloorVehicle loadFloorVehicle(const std::string& path) {
  // The library's reader validates the file (unknown keys, ranges, allocation rank) and names
  // the field in its errors.
  return fromVehicle(so3nmpc::Vehicle(so3nmpc::loadVehicleConfig(path)));
}

FloorModel::FloorModel(const FloorVehicle& v, const FloorSettings& s) : v_(v), set_(s) {
  dt_ = s.dt;
  sub_ = std::max(1, static_cast<int>(std::lround(s.dt / s.substep)));
  h_ = dt_ / sub_;
  N_ = static_cast<int>(std::lround(s.duration / s.dt));
  if (N_ < 1) throw std::invalid_argument("duration shorter than one command interval");
  const double tu = s.no_lag ? 0.0 : v.tau_up, td = s.no_lag ? 0.0 : v.tau_down;
  eu_ = tu > 0.0 ? std::exp(-h_ / tu) : 0.0;
  ed_ = td > 0.0 ? std::exp(-h_ / td) : 0.0;
  Am_ = v.A.bottomRows(3);
}

Eigen::VectorXd FloorModel::initialState(const Eigen::Vector4d& q_wxyz, const Eigen::Vector3d& w0) const {
  const Eigen::Vector4d q = q_wxyz / q_wxyz.norm();
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  Eigen::VectorXd x0(nx());
  x0(0) = 2 * (x * z - w * y);
  x0(1) = 2 * (y * z + w * x);
  x0(2) = 1 - 2 * (x * x + y * y);
  x0.segment<3>(3) = w0;
  x0(6) = 0.0;
  x0(7) = 0.0;
  x0.tail(n()).setConstant(v_.m * kG / n());
  return x0;
}

void FloorModel::step(const double* x, const double* u, double* xn, double* zmin_sub) const {
  const int n = v_.n;
  double s0 = x[0], s1 = x[1], s2 = x[2];
  double w0 = x[3], w1 = x[4], w2 = x[5];
  double z = x[6], vz = x[7];
  double f[16];
  for (int i = 0; i < n; ++i) f[i] = x[8 + i];
  const Eigen::Matrix3d& J = v_.J;
  const Eigen::Matrix3d& Ji = v_.Jinv;
  const double inv_m = 1.0 / v_.m;
  for (int k = 0; k < sub_; ++k) {
    double M0 = 0.0, M1 = 0.0, M2 = 0.0, T = 0.0;
    for (int i = 0; i < n; ++i) {
      const double c = u[i];
      f[i] = c + (f[i] - c) * (c > f[i] ? eu_ : ed_);
      M0 += Am_(0, i) * f[i];
      M1 += Am_(1, i) * f[i];
      M2 += Am_(2, i) * f[i];
      T += f[i];
    }
    const double Jw0 = J(0, 0) * w0 + J(0, 1) * w1 + J(0, 2) * w2;
    const double Jw1 = J(1, 0) * w0 + J(1, 1) * w1 + J(1, 2) * w2;
    const double Jw2 = J(2, 0) * w0 + J(2, 1) * w1 + J(2, 2) * w2;
    const double r0 = M0 - (w1 * Jw2 - w2 * Jw1);
    const double r1 = M1 - (w2 * Jw0 - w0 * Jw2);
    const double r2 = M2 - (w0 * Jw1 - w1 * Jw0);
    w0 += h_ * (Ji(0, 0) * r0 + Ji(0, 1) * r1 + Ji(0, 2) * r2);
    w1 += h_ * (Ji(1, 0) * r0 + Ji(1, 1) * r1 + Ji(1, 2) * r2);
    w2 += h_ * (Ji(2, 0) * r0 + Ji(2, 1) * r1 + Ji(2, 2) * r2);
    const double p0 = h_ * w0, p1 = h_ * w1, p2 = h_ * w2;
    const double th2 = p0 * p0 + p1 * p1 + p2 * p2;
    const double th = std::sqrt(th2);
    const double ca = std::cos(th);
    double sa, cb;
    if (th > 1e-12) {
      sa = std::sin(th) / th;
      cb = (1.0 - ca) / th2;
    } else {
      sa = 1.0;
      cb = 0.5;
    }
    const double d = cb * (p0 * s0 + p1 * s1 + p2 * s2);
    const double n0 = s0 * ca - sa * (p1 * s2 - p2 * s1) + d * p0;
    const double n1 = s1 * ca - sa * (p2 * s0 - p0 * s2) + d * p1;
    const double n2 = s2 * ca - sa * (p0 * s1 - p1 * s0) + d * p2;
    s0 = n0;
    s1 = n1;
    s2 = n2;
    vz += h_ * (T * s2 * inv_m - kG);
    z += h_ * vz;
    if (zmin_sub && z < *zmin_sub) *zmin_sub = z;
  }
  xn[0] = s0;
  xn[1] = s1;
  xn[2] = s2;
  xn[3] = w0;
  xn[4] = w1;
  xn[5] = w2;
  xn[6] = z;
  xn[7] = vz;
  for (int i = 0; i < n; ++i) xn[8 + i] = f[i];
}

void FloorModel::jacobian(const double* x, const double* u, Eigen::MatrixXd* A, Eigen::MatrixXd* B,
                          double rel) const {
  const int nx_ = nx(), n = v_.n;
  A->resize(nx_, nx_);
  B->resize(nx_, n);
  double xp[32], up[16], fp[32], fm[32];
  std::copy(x, x + nx_, xp);
  std::copy(u, u + n, up);
  for (int j = 0; j < nx_ + n; ++j) {
    double* v = j < nx_ ? &xp[j] : &up[j - nx_];
    const double v0 = *v;
    const double e = rel * (1.0 + std::abs(v0));
    *v = v0 + e;
    step(xp, up, fp);
    *v = v0 - e;
    step(xp, up, fm);
    *v = v0;
    const double inv = 1.0 / (2.0 * e);
    for (int r = 0; r < nx_; ++r) {
      const double d = structural(r, j) ? (fp[r] - fm[r]) * inv : 0.0;
      if (j < nx_)
        (*A)(r, j) = d;
      else
        (*B)(r, j - nx_) = d;
    }
  }
}

bool FloorModel::structural(int row, int col) const {
  // rows/cols of x: 0-2 s, 3-5 w, 6 z, 7 vz, 8.. f; cols nx.. u.
  const int nx_ = nx();
  auto kind = [&](int i) { return i < 3 ? 0 : i < 6 ? 1 : i == 6 ? 2 : i == 7 ? 3 : 4; };
  const int rk = kind(row);
  if (col >= nx_) {  // command u_i: f_i, and through it w, s, z, vz
    return rk <= 3 || row == 8 + (col - nx_);
  }
  switch (kind(col)) {
    case 0: return rk == 0 || rk == 2 || rk == 3;   // s: s, z, vz
    case 1: return rk <= 3;                         // w: s, w, z, vz
    case 2: return rk == 2;                         // z: z
    case 3: return rk == 2 || rk == 3;              // vz: z, vz
    default: return rk <= 3 || row == col;          // f_i: s, w, z, vz, f_i
  }
}

FloorModel::Rollout FloorModel::simulate(const Eigen::VectorXd& x0, const Eigen::MatrixXd& U) const {
  Rollout r;
  r.xs.assign(static_cast<std::size_t>(N_ + 1), x0);
  r.z_end.resize(static_cast<std::size_t>(N_));
  double zsub = 0.0, znode = 0.0;
  Eigen::VectorXd u(n());
  for (int k = 0; k < N_; ++k) {
    u = U.row(k).transpose();
    step(r.xs[static_cast<std::size_t>(k)].data(), u.data(), r.xs[static_cast<std::size_t>(k + 1)].data(), &zsub);
    const double z = r.xs[static_cast<std::size_t>(k + 1)](6);
    r.z_end[static_cast<std::size_t>(k)] = z;
    znode = std::min(znode, z);
  }
  r.zmin_nodes = znode;
  r.zmin_sub = zsub;
  r.x_end = r.xs.back();
  return r;
}

Eigen::Vector3d FloorModel::endConstraints(const Eigen::VectorXd& xe) const {
  double w2 = xe(3) * xe(3) + xe(4) * xe(4);
  if (!set_.yaw_free_end) w2 += xe(5) * xe(5);
  return Eigen::Vector3d(xe(2) - kLevel, kRate2 - w2, xe(7));
}

double FloorModel::endViolation(const Eigen::VectorXd& xe) const {
  const Eigen::Vector3d c = endConstraints(xe);
  return std::max({0.0, -c(0), -c(1), -c(2)});
}

Eigen::VectorXd boxLsq(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double lo, double hi) {
  const int n = static_cast<int>(A.cols());
  Eigen::VectorXd f = Eigen::VectorXd::Constant(n, 0.5 * (lo + hi));
  std::vector<bool> free(static_cast<std::size_t>(n), true);
  for (int it = 0; it < n; ++it) {
    std::vector<int> fi;
    Eigen::VectorXd r = b;
    for (int i = 0; i < n; ++i) {
      if (free[static_cast<std::size_t>(i)])
        fi.push_back(i);
      else
        r -= A.col(i) * f(i);
    }
    if (!fi.empty()) {
      Eigen::MatrixXd Af(A.rows(), static_cast<int>(fi.size()));
      for (std::size_t c = 0; c < fi.size(); ++c) Af.col(static_cast<int>(c)) = A.col(fi[c]);
      const Eigen::VectorXd sol = Af.completeOrthogonalDecomposition().solve(r);
      for (std::size_t c = 0; c < fi.size(); ++c) f(fi[c]) = sol(static_cast<int>(c));
    }
    bool bad = false;
    for (int i : fi) {
      if (f(i) < lo || f(i) > hi) {
        f(i) = std::clamp(f(i), lo, hi);
        free[static_cast<std::size_t>(i)] = false;
        bad = true;
      }
    }
    if (!bad) break;
  }
  for (int i = 0; i < n; ++i) f(i) = std::clamp(f(i), lo, hi);
  return f;
}

std::vector<Guess> feedbackGuesses(const FloorModel& model, const Eigen::VectorXd& x0) {
  const FloorVehicle& v = model.vehicle();
  const int n = v.n, N = model.N();
  const Eigen::Matrix3d& J = v.J;
  const double alpha_max =
      std::min(std::min(v.A.row(1).cwiseMax(0.0).sum(), v.A.row(2).cwiseMax(0.0).sum()) * v.fmax /
                   std::max(J(0, 0), J(1, 1)),
               200.0);
  Eigen::Vector3d Mmax;
  for (int j = 0; j < 3; ++j) Mmax(j) = v.A.row(1 + j).cwiseMax(0.0).sum() * v.fmax;
  const bool upside_down_exactly = !(std::abs(x0(2)) < 1.0 - 1e-9);

  auto feedback = [&](double kp, double frac, double kd, double kv, double wyaw, bool gyro,
                      const Eigen::Vector3d& axis0) {
    Eigen::MatrixXd U(N, n);
    Eigen::VectorXd st = x0, nxt(model.nx());
    for (int k = 0; k < N; ++k) {
      const Eigen::Vector3d u = st.head<3>(), wk = st.segment<3>(3);
      const double vzk = st(7);
      const Eigen::Vector3d e(-u(1), u(0), 0.0);
      const double en = e.norm();
      const double ang = std::atan2(en, u(2));
      const Eigen::Vector3d axis =
          en > 1e-6 ? Eigen::Vector3d(e / en) : (u(2) < 0 ? axis0 : Eigen::Vector3d::Zero());
      double mag = std::min(kp * ang, std::sqrt(2.0 * frac * alpha_max * ang));
      if (gyro) mag = std::min(mag, frac * alpha_max / std::max(std::abs(wk(2)), 1e-3));
      const Eigen::Vector3d wdes = axis * mag;
      Eigen::Vector3d M;
      if (gyro)
        M = J * (kd * (wdes - wk) - wk.cross(wdes)) + wk.cross(J * wk);
      else
        M = kd * (J * (wdes - wk));
      M = M.cwiseMax(-Mmax).cwiseMin(Mmax);
      double T, wT;
      if (u(2) > 0.2) {
        T = std::min(v.m * (kG - kv * vzk) / u(2), n * v.fmax);
        wT = 1.0;
      } else {
        T = 0.0;
        wT = 0.05;
      }
      const Eigen::Vector4d W(wT, 20.0, 20.0, wyaw);
      const Eigen::MatrixXd WA = W.asDiagonal() * v.A;
      const Eigen::Vector4d bw = W.cwiseProduct(Eigen::Vector4d(T, M(0), M(1), M(2)));
      const Eigen::VectorXd cmd = boxLsq(WA, bw, v.fmin, v.fmax);
      U.row(k) = cmd.transpose();
      model.step(st.data(), cmd.data(), nxt.data());
      st = nxt;
    }
    return U;
  };

  std::vector<Guess> out;
  char buf[128];
  for (double kp : {4.0, 8.0})
    for (double frac : {0.3, 0.6})
      for (double kd : {15.0, 30.0})
        for (double kv : {3.0, 8.0})
          for (double wyaw : {1.0, 6.0, 30.0})
            for (bool gyro : {true, false})
              for (int ax = 0; ax < 2; ++ax) {
                if (!upside_down_exactly && ax == 1) continue;
                const Eigen::Vector3d axis0 = ax == 0 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
                Guess g;
                g.U = feedback(kp, frac, kd, kv, wyaw, gyro, axis0);
                const FloorModel::Rollout r = model.simulate(x0, g.U);
                g.loss = -r.zmin_nodes;
                g.violation = model.endViolation(r.x_end);
                std::snprintf(buf, sizeof buf, "fb(kp%g,a%g,kd%g,kv%g,y%g,%s%s)", kp, frac, kd, kv,
                              wyaw, gyro ? "gyro" : "mom", ax ? ",ay" : "");
                g.name = buf;
                out.push_back(std::move(g));
              }
  auto key = [](const Guess& g) {
    const bool bad = g.violation > 1e-3;
    return std::make_pair(bad, bad ? g.violation : g.loss);
  };
  std::stable_sort(out.begin(), out.end(), [&](const Guess& a, const Guess& b) { return key(a) < key(b); });
  return out;
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool q = false;
  for (char c : line) {
    if (c == '"') {
      q = !q;
    } else if (c == ',' && !q) {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

Guess logGuess(const FloorModel& model, const Eigen::VectorXd& x0, const std::string& path,
               double t_event) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> hdr = splitCsv(line);
  const int n = model.n(), N = model.N();
  auto col = [&](const std::string& name) {
    const auto it = std::find(hdr.begin(), hdr.end(), name);
    if (it == hdr.end()) throw std::runtime_error(path + ": no column " + name);
    return static_cast<int>(it - hdr.begin());
  };
  const int ct = col("t_s");
  std::vector<int> cc;
  for (int i = 0; i < n; ++i) cc.push_back(col("thrust_cmd_" + std::to_string(i) + "_N"));
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(N, n);
  Eigen::VectorXd cnt = Eigen::VectorXd::Zero(N);
  Eigen::VectorXd last = Eigen::VectorXd::Constant(n, model.vehicle().m * kG / n);
  const double dt = model.dt();
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() != hdr.size())
      throw std::runtime_error(path + ": a row of " + std::to_string(f.size()) +
                               " fields under a header of " + std::to_string(hdr.size()));
    const double t = std::stod(f[static_cast<std::size_t>(ct)]) - t_event;
    if (t < -1e-9) continue;
    const int k = static_cast<int>(std::floor(t / dt + 1e-9));
    if (k >= N) break;
    for (int i = 0; i < n; ++i) sum(k, i) += std::stod(f[static_cast<std::size_t>(cc[static_cast<std::size_t>(i)])]);
    cnt(k) += 1.0;
  }
  Guess g;
  g.name = "log";
  g.U.resize(N, n);
  for (int k = 0; k < N; ++k) {
    if (cnt(k) > 0) last = sum.row(k).transpose() / cnt(k);
    for (int i = 0; i < n; ++i)
      g.U(k, i) = std::clamp(last(i), model.vehicle().fmin, model.vehicle().fmax);
  }
  const FloorModel::Rollout r = model.simulate(x0, g.U);
  g.loss = -r.zmin_nodes;
  g.violation = model.endViolation(r.x_end);
  return g;
}

}  // namespace so3floor
