#pragma once
// Private kernels of the Riccati IPM for the small fixed sizes of this OCP:
// a column-compressed copy of the (sparse) dynamics matrices and an unblocked
// Cholesky with row-oriented triangular solves. Eigen's general products
// pack and block even 16x16 fixed-size operands, which dominated the first
// profile; these loops touch only the structural non-zeros.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>

namespace amflow::wbmpc::detail {

/// Non-zeros of a Rows x Cols matrix, column by column: (row, value).
template <int Rows, int Cols>
struct SparseColumns {
  std::array<std::int16_t, Cols + 1> start{};
  std::array<std::int16_t, Rows * Cols> row{};
  std::array<std::int16_t, Rows * Cols> col{};
  std::array<double, Rows * Cols> val{};

  template <class M>
  void assign(const M& m) {
    int n = 0;
    for (int c = 0; c < Cols; ++c) {
      start[static_cast<std::size_t>(c)] = static_cast<std::int16_t>(n);
      for (int r = 0; r < Rows; ++r) {
        const double v = m(r, c);
        if (v != 0.0) {
          row[static_cast<std::size_t>(n)] = static_cast<std::int16_t>(r);
          col[static_cast<std::size_t>(n)] = static_cast<std::int16_t>(c);
          val[static_cast<std::size_t>(n)] = v;
          ++n;
        }
      }
    }
    start[Cols] = static_cast<std::int16_t>(n);
  }

  /// y += M x (one flat loop over the non-zeros: they are few and the
  /// per-column loops would be mostly overhead).
  template <class X, class Y>
  void mul_add(const X& x, Y& y) const {
    const int n = start[Cols];
    for (int e = 0; e < n; ++e) {
      const auto i = static_cast<std::size_t>(e);
      y(row[i]) += val[i] * x(col[i]);
    }
  }
  /// y += M^T x.
  template <class X, class Y>
  void tmul_add(const X& x, Y& y) const {
    const int n = start[Cols];
    for (int e = 0; e < n; ++e) {
      const auto i = static_cast<std::size_t>(e);
      y(col[i]) += val[i] * x(row[i]);
    }
  }
  /// Out.col(c) += sum_e val_e * In.col(row_e) over column c: Out += In * M.
  template <class In, class Out>
  void right_mul_add(const In& in, Out& out) const {
    for (int c = 0; c < Cols; ++c)
      for (int e = start[static_cast<std::size_t>(c)]; e < start[static_cast<std::size_t>(c) + 1]; ++e)
        out.col(c) += val[static_cast<std::size_t>(e)] * in.col(row[static_cast<std::size_t>(e)]);
  }
};

/// In-place lower Cholesky of a symmetric positive definite N x N matrix
/// (lower triangle read and overwritten; inv_diag receives 1 / L(i,i)).
/// Returns false on a non-positive or non-finite pivot.
template <int N, class M, class V>
bool cholesky_in_place(M& a, V& inv_diag) {
  for (int j = 0; j < N; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double l = std::sqrt(d);
    a(j, j) = l;
    inv_diag(j) = 1.0 / l;
    for (int i = j + 1; i < N; ++i) {
      double s = a(i, j);
      for (int k = 0; k < j; ++k) s -= a(i, k) * a(j, k);
      a(i, j) = s * inv_diag(j);
    }
  }
  return true;
}

/// X <- L^{-1} X for a row-major X (rows are contiguous, so each update is a
/// vectorised axpy of a full row).
template <int N, class L, class V, class X>
void forward_solve_rows(const L& l, const V& inv_diag, X& x) {
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < i; ++k) x.row(i) -= l(i, k) * x.row(k);
    x.row(i) *= inv_diag(i);
  }
}

/// x <- L^{-1} x.
template <int N, class L, class V, class X>
void forward_solve(const L& l, const V& inv_diag, X& x) {
  for (int i = 0; i < N; ++i) {
    double s = x(i);
    for (int k = 0; k < i; ++k) s -= l(i, k) * x(k);
    x(i) = s * inv_diag(i);
  }
}

/// x <- L^{-T} x.
template <int N, class L, class V, class X>
void backward_solve_transposed(const L& l, const V& inv_diag, X& x) {
  for (int i = N - 1; i >= 0; --i) {
    double s = x(i);
    for (int k = i + 1; k < N; ++k) s -= l(k, i) * x(k);
    x(i) = s * inv_diag(i);
  }
}

/// out -= a^T b for row-major a (R x NA) and b (R x NB), one column of the
/// result at a time in an accumulator (rows of a are contiguous, each
/// b(r, j) is broadcast once per column).
/// With BLower, b is lower triangular (b(r, j) = 0 for r < j) and those
/// rows are skipped (exact).
template <int R, int NA, int NB, bool BLower = false, class A, class B, class Out>
void sub_at_b(const A& a, const B& b, Out& out) {
  for (int j = 0; j < NB; ++j) {
    const int r0 = BLower ? j : 0;
    if (r0 >= R) break;
    Eigen::Matrix<double, NA, 1> acc = a.row(r0).transpose() * b(r0, j);
    for (int r = r0 + 1; r < R; ++r) acc.noalias() += a.row(r).transpose() * b(r, j);
    out.col(j) -= acc;
  }
}

/// Symmetric out -= a^T a for a row-major a (R x N): only the lower triangle
/// is computed (from the even row at or above the diagonal, keeping packets
/// aligned), then mirrored. `out` must be symmetric on entry.
/// With ALower, a is lower triangular (a(r, j) = 0 for r < j) and those rows
/// are skipped (exact).
template <int R, int N, bool ALower = false, int J = 0, class A, class Out>
void sub_ata_lower(const A& a, Out& out) {
  if constexpr (J < N) {
    constexpr int kJ0 = J & ~1;
    constexpr int kLen = N - kJ0;
    constexpr int kR0 = ALower ? J : 0;
    if constexpr (kR0 < R) {
      Eigen::Matrix<double, kLen, 1> acc =
          a.row(kR0).template segment<kLen>(kJ0).transpose() * a(kR0, J);
      for (int r = kR0 + 1; r < R; ++r)
        acc.noalias() += a.row(r).template segment<kLen>(kJ0).transpose() * a(r, J);
      out.col(J).template segment<kLen>(kJ0) -= acc;
    }
    sub_ata_lower<R, N, ALower, J + 1>(a, out);
  } else {
    for (int j = 1; j < N; ++j)
      for (int i = 0; i < j; ++i) out(i, j) = out(j, i);
  }
}

}  // namespace amflow::wbmpc::detail
