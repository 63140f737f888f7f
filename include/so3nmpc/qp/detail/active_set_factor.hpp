#pragma once
// Private to DenseQpSolver: the Goldfarb–Idnani factorisation of the active set.
//
// With G = L Lᵀ (the Cholesky factor of the regularised Hessian) and N the q active constraint
// normals (columns), keep J = L⁻ᵀ Q and upper-triangular R such that L⁻¹ N = Q [R; 0]. Then
//   J Jᵀ = G⁻¹,   J₁ᵀ N = R,   J₂ᵀ N = 0        (J = [J₁ J₂], J₁ the first q columns),
// so J₂ spans the null space of the active normals in the metric of G. Adding or removing a
// normal is a sequence of Givens rotations (O(n²)), never a refactorisation.
#include <Eigen/Core>

namespace so3nmpc::qp::detail {

class ActiveSetFactor {
 public:
  /// Allocates the n×n buffers; the only allocating member.
  explicit ActiveSetFactor(int n);

  /// Empty active set: J = J0 (= L⁻ᵀ), q = 0.
  void reset(const Eigen::MatrixXd& J0);

  int size() const { return q_; }
  int dim() const { return n_; }

  /// d = Jᵀ (sign · e_i): the image of the normal of a bound on variable i.
  void projectBound(int i, double sign, Eigen::VectorXd& d) const;
  /// d = Jᵀ (sign · a) for a dense normal a (contiguous, length n).
  void projectNormal(const Eigen::Ref<const Eigen::VectorXd>& a, double sign, Eigen::VectorXd& d) const;

  /// Euclidean norm of the part of d outside the active span, ‖d₂‖ = ‖d[q..n)‖.
  double freeNorm(const Eigen::VectorXd& d) const;

  /// Primal direction z = J₂ d₂ and dual direction r = R⁻¹ d₁ (first q entries) for the normal
  /// whose image is d.
  void directions(const Eigen::VectorXd& d, Eigen::VectorXd& z, Eigen::VectorXd& r) const;

  /// Appends the normal whose image is d (modified: rotated so that d[q+1..n) = 0).
  /// The caller guarantees freeNorm(d) > 0.
  void append(Eigen::VectorXd& d);

  /// Removes the normal at active position pos (0 ≤ pos < q). If d is given it is the image of a
  /// normal under the old J and is rotated to stay its image under the new J.
  void remove(int pos, Eigen::VectorXd* d);

  /// Solution of the equality-constrained QP  min ½xᵀGx + linᵀx  s.t.  n_jᵀ x = b_j (j < q):
  ///   x = J₁ R⁻ᵀ b − J₂ J₂ᵀ lin,   u = R⁻¹ (R⁻ᵀ b + J₁ᵀ lin),   G x + lin = N u.
  /// `work` is n long; b and u use their first q entries.
  void solveEquality(const Eigen::VectorXd& lin, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                     Eigen::VectorXd& u, Eigen::VectorXd& work) const;

 private:
  /// Rotates columns (i, j) of J: col_i ← c·col_i + s·col_j, col_j ← −s·col_i + c·col_j.
  void rotateColumns(int i, int j, double c, double s);

  int n_;
  int q_ = 0;
  Eigen::MatrixXd J_;
  Eigen::MatrixXd R_;
};

}  // namespace so3nmpc::qp::detail
