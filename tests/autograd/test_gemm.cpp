// The GEMM backend (autograd/gemm.hpp): every op, assigned and added, in
// float and double, on each engine, against a plain triple loop in long
// double; the backend's choice of kernel for the paper's shapes; shape errors.
#include <gtest/gtest.h>

#include <aerograd/autograd/gemm.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "tape_test_util.hpp"

namespace {
using ag::Mat;
using ag::gemm::Engine;
using ag::gemm::Op;
using ag::gemm::Write;

struct Shape {
  Eigen::Index m, n, k;
};

// Small and odd shapes, and the paper's (batch 64, widths 16/19/128, outputs 1/6/27).
const std::vector<Shape> kShapes = {{1, 1, 1},     {3, 5, 7},      {17, 9, 33},   {8, 8, 8},     {64, 128, 16},
                                    {64, 128, 19}, {64, 128, 128}, {64, 6, 128},  {64, 1, 128},  {64, 27, 128},
                                    {128, 128, 64}, {19, 128, 64}, {128, 6, 64},  {1, 128, 16}, {64, 128, 6}};

template <class T>
Mat<T> random(ag::Rng& rng, Eigen::Index r, Eigen::Index c) {
  return ag::test::normal_matrix(rng, r, c).cast<T>();
}

// c0 + op(a, b) by the definition, summed in long double.
template <class T>
Mat<long double> reference(Op op, const Mat<T>& a, const Mat<T>& b, const Mat<T>& c0, const Shape& s) {
  Mat<long double> c = c0.template cast<long double>();
  for (Eigen::Index j = 0; j < s.n; ++j)
    for (Eigen::Index i = 0; i < s.m; ++i) {
      long double sum = 0;
      for (Eigen::Index p = 0; p < s.k; ++p) {
        const T av = op == Op::tn ? a(p, i) : a(i, p);
        const T bv = op == Op::nt ? b(j, p) : b(p, j);
        sum += static_cast<long double>(av) * static_cast<long double>(bv);
      }
      c(i, j) += sum;
    }
  return c;
}

template <class T>
void check_all(T tolerance) {
  ag::Rng rng(7);
  for (Op op : {Op::nn, Op::nt, Op::tn})
    for (const Shape& s : kShapes)
      for (Engine engine : {Engine::automatic, Engine::eigen, Engine::xsmm})
        for (Write write : {Write::assign, Write::add, Write::onto}) {
          const bool accumulate = write != Write::assign;
          const Mat<T> a = op == Op::tn ? random<T>(rng, s.k, s.m) : random<T>(rng, s.m, s.k);
          const Mat<T> b = op == Op::nt ? random<T>(rng, s.n, s.k) : random<T>(rng, s.k, s.n);
          const Mat<T> c0 = accumulate ? random<T>(rng, s.m, s.n) : Mat<T>::Zero(s.m, s.n);
          // Assigned: the destination starts with a wrong shape and garbage.
          Mat<T> c = accumulate ? c0 : Mat<T>::Constant(2, 3, T(1e30));
          ag::gemm::product(op, a, b, c, write, engine);
          ASSERT_EQ(c.rows(), s.m);
          ASSERT_EQ(c.cols(), s.n);
          const Mat<long double> expected = reference(op, a, b, c0, s);
          // Each element's error is bounded by k roundings of its terms' magnitudes.
          const long double scale = static_cast<long double>(s.k + 1) * std::sqrt(static_cast<long double>(s.k)) + 1;
          const long double err = (c.template cast<long double>() - expected).cwiseAbs().maxCoeff();
          EXPECT_LE(err, tolerance * scale) << "op " << static_cast<int>(op) << " m " << s.m << " n " << s.n << " k "
                                            << s.k << " engine " << static_cast<int>(engine) << " write "
                                            << static_cast<int>(write);
        }
}

TEST(Gemm, EveryOpAndEngineMatchesTheDefinitionInFloat) { check_all<float>(1e-6f); }
TEST(Gemm, EveryOpAndEngineMatchesTheDefinitionInDouble) { check_all<double>(1e-15); }

TEST(Gemm, BackendIsTheConfiguredOne) {
  EXPECT_STREQ(ag::gemm::backend(), AEROGRAD_GEMM);
  const std::string described = ag::gemm::describe();
  EXPECT_EQ(described.rfind(AEROGRAD_GEMM, 0), 0u) << described;
  EXPECT_EQ(ag::gemm::target().empty(), std::string(AEROGRAD_GEMM) == "eigen");
}

// The shapes of a batch-64 update of the paper's networks run on libxsmm
// kernels in an xsmm build (a build whose libxsmm silently fell back to
// Eigen fails here); one-row and one-column products stay on Eigen.
TEST(Gemm, XsmmRunsTheBatchProductsAndLeavesOneRowOrColumnToEigen) {
  const bool xsmm = std::string(AEROGRAD_GEMM) == "xsmm";
  for (Op op : {Op::nn, Op::nt, Op::tn}) {
    EXPECT_EQ(ag::gemm::uses_xsmm<float>(op, 64, 128, 128), xsmm) << static_cast<int>(op);
    EXPECT_EQ(ag::gemm::uses_xsmm<double>(op, 64, 128, 128), xsmm) << static_cast<int>(op);
  }
  EXPECT_EQ(ag::gemm::uses_xsmm<float>(Op::nn, 64, 128, 16), xsmm);
  EXPECT_EQ(ag::gemm::uses_xsmm<float>(Op::nn, 64, 6, 128), xsmm);   // an actor's output layer
  EXPECT_EQ(ag::gemm::uses_xsmm<float>(Op::nt, 64, 19, 128), xsmm);
  EXPECT_EQ(ag::gemm::uses_xsmm<float>(Op::nt, 64, 128, 1), xsmm);   // through a critic's output layer
  EXPECT_EQ(ag::gemm::uses_xsmm<float>(Op::tn, 19, 128, 64), xsmm);
  EXPECT_EQ(ag::gemm::uses_xsmm<float>(Op::tn, 128, 6, 64), xsmm);
  EXPECT_FALSE(ag::gemm::uses_xsmm<float>(Op::nn, 64, 1, 128));  // a critic's value
  EXPECT_FALSE(ag::gemm::uses_xsmm<float>(Op::tn, 128, 1, 64));  // its weight gradient
  EXPECT_FALSE(ag::gemm::uses_xsmm<float>(Op::nn, 1, 128, 16));  // one observation
}

// Write::add adds the complete product: added twice onto zero, exactly
// twice it (the tape's "backward twice, twice the gradient"), on every engine.
TEST(Gemm, AddingAProductTwiceGivesExactlyTwiceIt) {
  ag::Rng rng(9);
  const Mat<double> a = random<double>(rng, 128, 64), b = random<double>(rng, 128, 128);
  for (Engine engine : {Engine::automatic, Engine::eigen, Engine::xsmm}) {
    Mat<double> once = Mat<double>::Zero(64, 128);
    ag::gemm::product(Op::tn, a, b, once, Write::add, engine);
    Mat<double> twice = once;
    ag::gemm::product(Op::tn, a, b, twice, Write::add, engine);
    EXPECT_EQ(twice, (2 * once).eval()) << static_cast<int>(engine);
  }
}

TEST(Gemm, SameInputsSameBits) {
  ag::Rng rng(8);
  const Mat<float> a = random<float>(rng, 64, 128), b = random<float>(rng, 64, 128);
  for (Op op : {Op::nt, Op::tn}) {
    Mat<float> c1, c2;
    ag::gemm::product(op, a, b, c1, Write::assign);
    ag::gemm::product(op, a, b, c2, Write::assign);
    EXPECT_EQ(c1, c2);
  }
}

TEST(Gemm, MismatchedShapesThrowNamingThem) {
  const Mat<float> a = Mat<float>::Ones(4, 3), b = Mat<float>::Ones(5, 2);
  Mat<float> c;
  try {
    ag::gemm::nn(a, b, c);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("(4x3)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(5x2)"), std::string::npos) << e.what();
  }
  Mat<float> wrong = Mat<float>::Zero(4, 3);
  EXPECT_THROW(ag::gemm::nn(a, Mat<float>::Ones(3, 2).eval(), wrong, Write::add), std::invalid_argument);
}

}  // namespace
