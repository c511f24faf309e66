#pragma once
// Least squares min ||b - A x|| by a streaming QR: the R factor of [A | b] is updated block by block,
// R <- R of [R; A_block | b_block]. Memory O(block_rows * (p+1)), never the full N x p matrix;
// numerically this is a QR of [A | b], not the normal equations. Two block updates (kernels.h):
//  - Householder: a structured Householder QR of [R; B] with R upper triangular (LAPACK's dtpqrt
//    idea): reflector k touches only row k of R and the rows of B, 2 m (p+1)^2 flops per m-row block.
//  - Preconditioned Cholesky QR, once R holds enough rows: [R; B] R^-1 = [I; B R^-1] is nearly
//    orthonormal, so the R factor of [R; B] is U R with U^T U = I + G, G = (B R^-1)^T (B R^-1), and
//    Cholesky QR of that well-conditioned matrix is as stable as Householder (its loss of
//    orthogonality is of order kappa^2 eps with kappa^2 <= 1 + trace(G)). B R^-1 is solved row by
//    row (backward stable), G is summed over up to kWindowRows rows with one R, and a block is
//    accepted only while the window's trace(G) stays <= kWindowTrace; any other block (the first
//    ones, one far larger than the rows so far, a rank-deficient R) takes the Householder update.
//    It reads each row once and writes B R^-1 once, where Householder sweeps the block p+1 times.
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Dense>

namespace sintonia::vrft {

class StreamingLeastSquares {
 public:
  /// A view of the row buffer: block_rows x (p+1), column-major, column p = target.
  using Buffer = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

  enum class Update { kPreconditioned, kHouseholder };  // kHouseholder: never the Gram update
  static constexpr double kWindowTrace = 1.0;
  static constexpr std::size_t kWindowRows = 4096;

  /// Throws std::invalid_argument naming "num_params" (0) or "block_rows" (< 1).
  explicit StreamingLeastSquares(std::size_t num_params, std::size_t block_rows = 512,
                                 Update update = Update::kPreconditioned);
  // buffer() views store_'s heap storage: moving keeps such a view valid, copying would not.
  StreamingLeastSquares(StreamingLeastSquares&&) = default;
  StreamingLeastSquares(const StreamingLeastSquares&) = delete;
  StreamingLeastSquares& operator=(const StreamingLeastSquares&) = delete;
  StreamingLeastSquares& operator=(StreamingLeastSquares&&) = delete;

  /// Appends one row phi (length num_params) with target b. No allocation.
  void add_row(std::span<const double> phi, double b) noexcept {
    for (std::size_t j = 0; j < p_; ++j) buf_[filled_ + j * ld_] = phi[j];
    buf_[filled_ + p_ * ld_] = b;
    ++rows_;
    if (++filled_ == block_rows_) flush_rows();
  }
  /// Folds the buffered rows, and any Gram window, into R.
  void flush();
  /// Block interface (no per-row call): fill rows [0, n) of buffer() (column p = target), then
  /// commit(n). Requires no rows pending from add_row().
  Buffer buffer() {
    return Buffer(buf_, static_cast<Eigen::Index>(block_rows_), static_cast<Eigen::Index>(p_ + 1),
                  Eigen::OuterStride<>(static_cast<Eigen::Index>(ld_)));
  }
  std::size_t block_rows() const { return block_rows_; }
  /// Throws std::invalid_argument naming "n" if n > block_rows or rows are pending from add_row().
  void commit(std::size_t n);
  /// Like commit(n), with column j of the block read from cols[j][0, n) instead of the buffer
  /// (cols[j] may point into buffer()); nothing is copied before the first reflector. Throws
  /// std::invalid_argument naming "cols" unless there is one per column (p+1), and as commit().
  void commit_columns(std::span<const double* const> cols, std::size_t n);

  std::size_t rows() const { return rows_; }
  /// Rows that took the preconditioned Gram update (the rest took Householder).
  std::size_t gram_rows() const { return gram_rows_; }
  std::size_t num_params() const { return p_; }
  /// Upper-triangular (p+1) x (p+1) R of [A | b] (flushes first).
  const Eigen::MatrixXd& r_augmented();
  /// Singular values of A (from R's leading p x p block), descending.
  Eigen::VectorXd singular_values();
  /// x = argmin ||b - A x|| by back substitution on R; requires full rank (check singular_values()).
  Eigen::VectorXd solve();
  /// Minimum-norm solution by SVD of R (for rank-deficient problems), truncating singular values
  /// below rel_tol * sigma_max.
  Eigen::VectorXd solve_min_norm(double rel_tol);
  /// ||b - A x||^2 for any x, from R: || R [x; -1] ||^2.
  double residual_sum_squares(const Eigen::VectorXd& x);

 private:
  static std::size_t check_params(std::size_t num_params, std::size_t block_rows);
  void flush_rows();  // the buffered rows into R or the Gram window
  void update(const double* const* src, std::size_t n);
  void fold();          // R <- U R for the Gram window, then a fresh preconditioner
  void precondition();  // rinv_ from R; the Gram update is tried only while R's diagonal is nonzero
  std::size_t p_;
  std::size_t block_rows_;
  std::size_t ld_;  // buffer column stride: block_rows rounded up to 8, plus 8 (no 4 KiB aliasing)
  std::size_t filled_ = 0;
  std::size_t rows_ = 0;
  std::vector<double> store_;  // the buffer, (p+1) columns of ld_, from a 64-byte boundary
  double* buf_;
  Eigen::MatrixXd r_;           // (p+1) x (p+1), upper triangular
  std::vector<double> work_;    // 2 (p+1): work space of the kernel
  std::vector<double*> dst_;
  Update method_;
  std::vector<double> solved_store_;
  double* solved_;              // B R^-1 D of the Gram update (D = diag R), (p+1) columns of ld_, aligned as buf_
  std::vector<double> acc_;     // the window's Gram sums, in the kernel's layout
  std::vector<double> rinv_;    // 1 / R(j,j)
  std::vector<double> gram_;    // (p+1) x (p+1) work space of fold()
  double window_trace_ = 0.0;
  std::size_t window_rows_ = 0;
  bool preconditioned_ = false;
  std::size_t gram_rows_ = 0;
};

}  // namespace sintonia::vrft
